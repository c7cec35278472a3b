"""The episode record of an eval run (DESIGN §4.2): its fields, writing one, checking one, and the
typed view the replay draws from.

:func:`validate_record` is what ``panovln metrics`` (and resuming) rely on: the traces are complete
and finite. :func:`parse_record` gives the replay an :class:`EpisodeRecord` with numpy traces and
checks every plan carries :data:`PLAN_FIELDS`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import DataError

# fields every record carries (DESIGN §4.2 table) ...
REQUIRED_FIELDS = ("episode_id", "scene_id", "instruction", "positions", "geodesic_to_goal",
                   "reference_locations", "actions", "stop_called", "plans")
# ... the metrics computed at run time ...
METRIC_FIELDS = ("ne", "os", "success", "spl", "ndtw", "sdtw", "path_length", "steps", "calls")
# ... and the fields of each entry of ``plans`` (one per policy call)
PLAN_FIELDS = ("step", "actions", "uncertainty", "executed", "latency_s")
_COMPATIBLE_FIX = ("episodes.jsonl must be written by a compatible 'panovln eval' (DESIGN §4.2); re-run the "
                   "eval with this panovln version")


def _floats(v: Any) -> list:
    return [float(x) for x in v]


def make_record(*, episode: Any, positions: Sequence, rotations: Sequence, geodesic_to_goal: Sequence[float],
                actions: Sequence[int], stop_called: bool, plans: Sequence[dict], metrics: dict,
                extra: dict | None = None) -> dict:
    """The JSONL record of one finished episode (ids as strings, numpy converted)."""
    rec: dict[str, Any] = {
        "episode_id": str(episode.episode_id),
        "scene_id": episode.scene_id,
        "trajectory_id": episode.trajectory_id,
        "instruction": episode.instruction_text,
        "positions": [_floats(p) for p in positions],
        "rotations": [_floats(r) for r in rotations],
        "geodesic_to_goal": [float(g) if not (isinstance(g, float) and math.isnan(g)) else math.inf
                             for g in geodesic_to_goal],
        "reference_locations": [_floats(p) for p in episode.reference_locations],
        "goal": _floats(episode.goal_position),
        "actions": [int(a) for a in actions],
        "stop_called": bool(stop_called),
        "plans": list(plans),
    }
    for k in METRIC_FIELDS:
        rec[k] = metrics[k]
    rec["mean_executed"] = metrics.get("mean_executed")
    if extra:
        rec.update(extra)
    return rec


def _require_fields(rec: dict, where: str) -> None:
    missing = [f for f in REQUIRED_FIELDS if f not in rec]
    if missing:
        raise DataError(f"episode record lacks required field(s): {', '.join(missing)}", where=where,
                        fix=_COMPATIBLE_FIX)


def validate_record(rec: Any, where: str) -> dict:
    """``rec`` with its id as a string, or a DataError naming ``where`` (corrupt or foreign traces)."""
    if not isinstance(rec, dict):
        raise DataError("an episode record is not a JSON object", where=where)
    _require_fields(rec, where)
    if len(rec["positions"]) != len(rec["geodesic_to_goal"]) or not rec["positions"]:
        raise DataError("positions and geodesic_to_goal must be non-empty and of equal length", where=where)
    for key in ("positions", "reference_locations"):
        _check_points(rec[key], key, where)
    if not all(isinstance(d, (int, float)) and not isinstance(d, bool) and not math.isnan(d)
               for d in rec["geodesic_to_goal"]):
        raise DataError("geodesic_to_goal holds a value that is not a number (NaN or text)", where=where,
                        fix="an unreachable goal is written as Infinity; repair or drop that record")
    rec["episode_id"] = str(rec["episode_id"])
    return rec


def _check_points(points: Any, key: str, where: str) -> None:
    """``points`` must be a list of [x, y, z] with finite numbers (metrics would turn NaN into nonsense)."""
    ok = isinstance(points, list) and all(
        isinstance(p, list) and len(p) == 3
        and all(isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in p)
        for p in points)
    if not ok:
        raise DataError(f"{key} must be a list of [x, y, z] with finite coordinates", where=where,
                        fix="the record is corrupt (NaN/Infinity or a malformed point); repair or drop that line")


@dataclass
class EpisodeRecord:
    """One finished episode of an eval run, as the replay needs it."""

    episode_id: str
    scene_id: str
    instruction: str
    positions: np.ndarray  # (N, 3)
    geodesic_to_goal: np.ndarray  # (N,)
    reference_locations: np.ndarray  # (M, 3)
    actions: list[int]
    stop_called: bool
    plans: list[dict]
    metrics: dict[str, Any]
    raw: dict[str, Any] = field(repr=False, default_factory=dict)

    @property
    def goal_position(self) -> np.ndarray | None:
        """The goal: the record's ``goal_position`` / ``goals`` if present, else the reference end."""
        for key in ("goal_position", "goal"):
            if key in self.raw:
                return np.asarray(self.raw[key], dtype=np.float64)
        goals = self.raw.get("goals")
        if goals:
            g = goals[0]
            return np.asarray(g["position"] if isinstance(g, dict) else g, dtype=np.float64)
        if len(self.reference_locations):
            return self.reference_locations[-1]
        return None

    def plan_at(self, index: int) -> tuple[int, dict] | None:
        """The policy call that planned the action taken from position ``index``: (call k, plan)."""
        best = None
        for k, p in enumerate(self.plans):
            if int(p["step"]) <= index:
                best = (k, p)
            else:
                break
        return best


def parse_record(obj: dict, where: str) -> EpisodeRecord:
    """The typed view of one record line (DataError naming ``where`` and the field when it is unusable)."""
    _require_fields(obj, where)
    try:
        pos = np.asarray(obj["positions"], dtype=np.float64).reshape(-1, 3)
        geo = np.asarray(obj["geodesic_to_goal"], dtype=np.float64).reshape(-1)
        ref = np.asarray(obj["reference_locations"], dtype=np.float64).reshape(-1, 3)
    except (TypeError, ValueError) as exc:
        raise DataError(
            f"episode record has malformed positions/geodesic_to_goal/reference_locations: {exc}",
            where=where,
            fix="positions and reference_locations are lists of [x, y, z]",
        ) from exc
    if len(pos) == 0:
        raise DataError("episode record has no positions", where=f"{where}: positions",
                        fix="positions holds the pose after reset and after every action")
    if len(geo) != len(pos):
        raise DataError(f"geodesic_to_goal has {len(geo)} values for {len(pos)} positions", where=where,
                        fix="the two lists must have the same length (DESIGN §4.2)")
    plans = list(obj["plans"] or [])
    for k, p in enumerate(plans):
        lack = [f for f in PLAN_FIELDS if f not in p]
        if lack:
            raise DataError(f"plans[{k}] lacks {', '.join(lack)}", where=where,
                            fix=f"each plan is {{{', '.join(PLAN_FIELDS)}}} (DESIGN §4.2)")
    metrics = {k: obj[k] for k in METRIC_FIELDS if k in obj}
    return EpisodeRecord(str(obj["episode_id"]), str(obj["scene_id"]), str(obj["instruction"]), pos, geo, ref,
                         [int(a) for a in obj["actions"]], bool(obj["stop_called"]), plans, metrics, obj)
