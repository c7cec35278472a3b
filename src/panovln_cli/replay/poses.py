"""Agent poses of a recorded episode: positions from the record, headings reconstructed.

Records (DESIGN §4.2) always carry ``positions``; the heading at each position comes from, in
order of preference: a per-position ``headings`` (radians) or ``rotations`` ([x,y,z,w]) list in the
record, else ``start_rotation`` (or ``start_heading``) integrated over the executed actions
(left = +turn angle, right = −turn angle, DESIGN §3), else the direction of the first forward
move integrated the same way (logged, since the very first turns are then guessed).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence

import numpy as np

from ..actions import LEFT, RIGHT, TURN_ANGLE_DEG
from ..erp import quat_to_heading
from ..rundir import EpisodeRecord
from ..sim.base import AgentState

log = logging.getLogger(__name__)


def integrate_headings(
    start_heading: float, actions: Sequence[int], n: int, turn_deg: float = TURN_ANGLE_DEG
) -> np.ndarray:
    """Heading after reset and after each action (``n`` values; extra positions keep the last)."""
    turn = math.radians(turn_deg)
    out = [start_heading]
    h = start_heading
    for a in actions:
        if a == LEFT:
            h += turn
        elif a == RIGHT:
            h -= turn
        out.append(h)
    arr = np.asarray(out[:n], dtype=np.float64)
    if len(arr) < n:
        arr = np.concatenate([arr, np.full(n - len(arr), arr[-1])])
    return arr


def _guess_start_heading(rec: EpisodeRecord, turn_deg: float) -> float:
    """Heading 0 looks along −Z, positive turns left: heading = atan2(−dx, −dz) of a forward move."""
    turn = math.radians(turn_deg)
    h = 0.0
    for i, a in enumerate(rec.actions):
        if i + 1 >= len(rec.positions):
            break
        d = rec.positions[i + 1] - rec.positions[i]
        if a not in (LEFT, RIGHT) and math.hypot(d[0], d[2]) > 1e-6:
            moved = math.atan2(-d[0], -d[2])
            return moved - h  # undo the turns made before this forward move
        if a == LEFT:
            h += turn
        elif a == RIGHT:
            h -= turn
    return 0.0


def record_headings(rec: EpisodeRecord, turn_deg: float = TURN_ANGLE_DEG) -> np.ndarray:
    n = len(rec.positions)
    raw = rec.raw
    if "headings" in raw and len(raw["headings"]) >= n:
        return np.asarray(raw["headings"][:n], dtype=np.float64)
    if "rotations" in raw and len(raw["rotations"]) >= n:
        return np.asarray([quat_to_heading(q) for q in raw["rotations"][:n]], dtype=np.float64)
    if "start_rotation" in raw:
        start = quat_to_heading(raw["start_rotation"])
    elif "start_heading" in raw:
        start = float(raw["start_heading"])
    else:
        start = _guess_start_heading(rec, turn_deg)
        log.info(
            "episode %s: no start rotation recorded; heading taken from the first forward move",
            rec.episode_id,
        )
    return integrate_headings(start, rec.actions, n, turn_deg)


def record_states(rec: EpisodeRecord, turn_deg: float = TURN_ANGLE_DEG) -> list[AgentState]:
    """One :class:`AgentState` per recorded position."""
    heads = record_headings(rec, turn_deg)
    return [AgentState.from_heading(p, h) for p, h in zip(rec.positions, heads)]
