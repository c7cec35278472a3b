"""Episodes and benchmarks, one owner (DESIGN §2, §4.1).

* ``format.py`` — the VLN-CE episode record and its files (the only reader/writer of them);
* ``paths.py`` — where R2R-CE / RxR-CE / synthetic / build-data dataset splits and scenes live;
* ``load.py`` — :func:`load_episodes` ``(cfg, split)``, what every command loads a benchmark with;
* ``manifest.py`` — a synthetic benchmark's manifest and config hash, :func:`synthetic_status`;
* ``synthetic.py`` + ``synthetic_instructions.py`` — the synthetic benchmark builder (procedural
  houses, episodes, template instructions) and its one rebuild rule (``ensure_synthetic_benchmark``);
* ``gt.py`` — ground truth rolled out by the shortest-path follower.
"""

from .load import load_episodes
from .manifest import SyntheticStatus, synthetic_status

__all__ = ["SyntheticStatus", "load_episodes", "synthetic_status"]
