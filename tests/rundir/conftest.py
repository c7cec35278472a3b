"""Run-directory tests build their runs with the replay's fakes (``tests/replay/replay_fakes.py``)."""

from __future__ import annotations

import sys
from pathlib import Path

_REPLAY = str(Path(__file__).resolve().parents[1] / "replay")
if _REPLAY not in sys.path:
    sys.path.insert(0, _REPLAY)
