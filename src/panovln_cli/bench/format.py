"""VLN-CE episode format (DESIGN §4.1): the in-memory record, reading, writing and validation.

The one module that reads and writes episode files; where a benchmark's files live is ``paths.py``,
and loading a configured benchmark (``load_episodes(cfg, split)``) is ``load.py``.

``{split}.json.gz`` holds ``{"episodes": [...], "instruction_vocab": {...}}`` (vocab optional; RxR-CE
``{split}_guide.json.gz`` files have none and carry ``instruction.language``); the ground truth
``{split}_gt.json.gz`` (``{split}_guide_gt.json.gz`` for RxR-CE) maps episode id (string) to
``{"actions": [int], "locations": [[x, y, z], ...]}``. Episode ids are strings in memory; files
written with :func:`save_episodes` keep integer ids when every id is a number (R2R-CE flavour).
Fields this module does not interpret survive a load/save round trip in ``Episode.extra``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DataError

DEFAULT_GOAL_RADIUS_M = 3.0
QUAT_TOLERANCE = 1e-3
_KNOWN_FIELDS = {"episode_id", "trajectory_id", "scene_id", "start_position", "start_rotation", "info",
                 "goals", "reference_path", "instruction"}


@dataclass
class Goal:
    position: np.ndarray
    radius: float = 3.0


@dataclass
class Episode:
    episode_id: str  # always a string in memory and in records (R2R-CE files use ints)
    scene_id: str
    start_position: np.ndarray  # (3,)
    start_rotation: np.ndarray  # (4,) [x, y, z, w]
    goals: list[Goal]
    instruction_text: str
    trajectory_id: Any = None
    reference_path: list[np.ndarray] = field(default_factory=list)
    geodesic_distance: float | None = None
    instruction_tokens: list[int] | None = None
    language: str | None = None
    gt_actions: list[int] | None = None
    gt_locations: list[np.ndarray] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def goal_position(self) -> np.ndarray:
        return self.goals[0].position

    @property
    def reference_locations(self) -> list[np.ndarray]:
        """Ground truth used for nDTW: gt ``locations`` when present, else ``reference_path``."""
        return self.gt_locations if self.gt_locations else self.reference_path


# ---------------------------------------------------------------- file names
def gt_path_for(path: str | os.PathLike) -> Path:
    """``val_unseen.json.gz`` -> ``val_unseen_gt.json.gz`` (``.json`` likewise)."""
    p = Path(path)
    name = p.name
    for suf in (".json.gz", ".json"):
        if name.endswith(suf):
            return p.with_name(name[: -len(suf)] + "_gt" + suf)
    return p.with_name(name + "_gt")


# ---------------------------------------------------------------- validation helpers
class _Ctx:
    def __init__(self, path: Path, index: int, eid: Any = None):
        self.path, self.index, self.eid = path, index, eid

    def err(self, fld: str, what: str, fix: str) -> DataError:
        who = f"episode {self.eid!s}" if self.eid is not None else f"episode #{self.index}"
        return DataError(f"{who}: '{fld}' {what}",
                         where=f"{self.path}: episodes[{self.index}] (episode_id={self.eid}) field '{fld}'",
                         fix=fix)


def _vec(ctx: _Ctx, fld: str, v: Any, n: int) -> np.ndarray:
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise ctx.err(fld, f"must be a list of {n} numbers, got {_short(v)}",
                      f"write {fld} as [{', '.join(['x', 'y', 'z', 'w'][:n]) if n <= 4 else '...'}]")
    if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        raise ctx.err(fld, f"must contain numbers only, got {_short(v)}", f"write {fld} as {n} numbers")
    arr = np.asarray(v, dtype=np.float64)
    if not np.isfinite(arr).all():
        raise ctx.err(fld, f"has a non-finite coordinate {_short(v)}",
                      "replace NaN/Infinity with real coordinates (or drop the episode)")
    return arr


def _short(v: Any) -> str:
    s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."


def _parse_episode(ctx: _Ctx, raw: Any, scenes_dir: Path | None) -> Episode:
    if not isinstance(raw, dict):
        raise ctx.err("episode", f"must be a JSON object, got {type(raw).__name__}", "each episode is an object")
    if isinstance(raw.get("episode_id"), (int, str)):
        ctx.eid = str(raw["episode_id"])
    for fld in ("episode_id", "scene_id", "start_position", "start_rotation", "goals", "instruction"):
        if fld not in raw:
            raise ctx.err(fld, "is missing", f"add '{fld}' (DESIGN §4.1 lists the required fields)")
    eid = raw["episode_id"]
    if isinstance(eid, bool) or not isinstance(eid, (int, str)) or (isinstance(eid, str) and not eid):
        raise ctx.err("episode_id", f"must be an integer or a non-empty string, got {_short(eid)}",
                      "use a unique integer or string id")
    ctx.eid = str(eid)
    scene = raw["scene_id"]
    if not isinstance(scene, str) or not scene:
        raise ctx.err("scene_id", f"must be a non-empty string, got {_short(scene)}",
                      "use a scene path relative to the scenes directory, e.g. mp3d/X/X.glb")
    if scenes_dir is not None and not (scenes_dir / scene).exists() and not Path(scene).is_absolute():
        raise ctx.err("scene_id", f"names an unknown scene '{scene}' (not under {scenes_dir})",
                      f"put the scene at {scenes_dir / scene} or point sim.scenes_dir at the scenes")
    pos = _vec(ctx, "start_position", raw["start_position"], 3)
    rot = _vec(ctx, "start_rotation", raw["start_rotation"], 4)
    norm = float(np.linalg.norm(rot))
    if abs(norm - 1.0) > QUAT_TOLERANCE:
        raise ctx.err("start_rotation", f"is not a unit quaternion (norm {norm:.4f})",
                      "write the rotation as a normalised quaternion [x, y, z, w]")
    goals_raw = raw["goals"]
    if not isinstance(goals_raw, list) or not goals_raw:
        raise ctx.err("goals", f"must be a non-empty list, got {_short(goals_raw)}",
                      'write goals as [{"position": [x, y, z], "radius": 3.0}]')
    goals = []
    for k, g in enumerate(goals_raw):
        if not isinstance(g, dict) or "position" not in g:
            raise ctx.err(f"goals[{k}].position", "is missing", 'each goal is {"position": [x, y, z], "radius": r}')
        gp = _vec(ctx, f"goals[{k}].position", g["position"], 3)
        rad = g.get("radius", DEFAULT_GOAL_RADIUS_M)
        if rad is None:
            rad = DEFAULT_GOAL_RADIUS_M
        if isinstance(rad, bool) or not isinstance(rad, (int, float)) or not math.isfinite(rad) or rad < 0:
            raise ctx.err(f"goals[{k}].radius", f"must be a finite number >= 0, got {_short(rad)}",
                          "use the success radius in metres (3.0 for R2R-CE)")
        goals.append(Goal(gp, float(rad)))
    ins = raw["instruction"]
    if not isinstance(ins, dict) or "instruction_text" not in ins:
        raise ctx.err("instruction.instruction_text", "is missing",
                      'write instruction as {"instruction_text": "..."}')
    text = ins["instruction_text"]
    if not isinstance(text, str):
        raise ctx.err("instruction.instruction_text", f"must be a string, got {_short(text)}", "write the text")
    tokens = ins.get("instruction_tokens")
    if tokens is not None and (not isinstance(tokens, list)
                               or not all(isinstance(t, int) and not isinstance(t, bool) for t in tokens)):
        raise ctx.err("instruction.instruction_tokens", "must be a list of integers",
                      "write token ids as integers or drop the field")
    lang = ins.get("language")
    if lang is not None and not isinstance(lang, str):
        raise ctx.err("instruction.language", f"must be a string, got {_short(lang)}", 'e.g. "en-US"')
    ref_raw = raw.get("reference_path") or []
    if not isinstance(ref_raw, list):
        raise ctx.err("reference_path", "must be a list of [x, y, z]", "write the path as a list of points")
    ref = [_vec(ctx, f"reference_path[{k}]", p, 3) for k, p in enumerate(ref_raw)]
    info = raw.get("info") or {}
    if not isinstance(info, dict):
        raise ctx.err("info", "must be an object", 'write info as {"geodesic_distance": d}')
    geo = info.get("geodesic_distance")
    if geo is not None and (isinstance(geo, bool) or not isinstance(geo, (int, float)) or math.isnan(geo) or geo < 0):
        raise ctx.err("info.geodesic_distance", f"must be a number >= 0, got {_short(geo)}",
                      "write the start-to-goal geodesic distance in metres")
    extra: dict[str, Any] = {k: v for k, v in raw.items() if k not in _KNOWN_FIELDS}
    ins_extra = {k: v for k, v in ins.items() if k not in ("instruction_text", "instruction_tokens", "language")}
    if ins_extra:
        extra["instruction"] = ins_extra
    info_extra = {k: v for k, v in info.items() if k != "geodesic_distance"}
    if info_extra:
        extra["info"] = info_extra
    return Episode(episode_id=str(eid), scene_id=scene, start_position=pos, start_rotation=rot, goals=goals,
                   instruction_text=text, trajectory_id=raw.get("trajectory_id"), reference_path=ref,
                   geodesic_distance=None if geo is None else float(geo), instruction_tokens=tokens,
                   language=lang, extra=extra)


def _attach_gt(path: Path, gt: Any, episodes: list[Episode]) -> None:
    if not isinstance(gt, dict):
        raise DataError("ground truth must be an object keyed by episode id", where=str(path),
                        fix='write {"<episode_id>": {"actions": [...], "locations": [[x,y,z], ...]}}')
    for ep in episodes:
        g = gt.get(ep.episode_id)
        if g is None:
            continue
        where = f"{path}: [{ep.episode_id!r}]"
        if not isinstance(g, dict):
            raise DataError(f"episode {ep.episode_id}: ground truth must be an object", where=where,
                            fix='write {"actions": [...], "locations": [...]}')
        acts = g.get("actions")
        if acts is not None:
            if not isinstance(acts, list) or not all(isinstance(a, int) and not isinstance(a, bool) and 0 <= a <= 3
                                                     for a in acts):
                raise DataError(f"episode {ep.episode_id}: 'actions' must be a list of action ids 0..3",
                                where=f"{where}.actions", fix="stop=0 forward=1 left=2 right=3")
            ep.gt_actions = list(acts)
        locs = g.get("locations")
        if locs is not None:
            ctx = _Ctx(path, -1, ep.episode_id)
            if not isinstance(locs, list):
                raise ctx.err("locations", "must be a list of [x, y, z]", "write one point per step")
            ep.gt_locations = [_vec(ctx, f"locations[{k}]", p, 3) for k, p in enumerate(locs)]
        rest = {k: v for k, v in g.items() if k not in ("actions", "locations")}
        if rest:
            ep.extra["gt"] = rest


# ---------------------------------------------------------------- load / save
def read_episodes(path: str | os.PathLike, gt_path: str | os.PathLike | None = "auto", *,
                  scenes_dir: str | os.PathLike | None = None,
                  check_scenes: bool | None = None) -> list[Episode]:
    """Read and validate a VLN-CE episode file (R2R-CE or RxR-CE flavour).

    ``gt_path="auto"`` reads ``*_gt.json.gz`` beside the file when it exists; ``None`` skips it.
    With ``scenes_dir`` every ``scene_id`` must exist there (``check_scenes=False`` turns that off).
    Any problem is a :class:`DataError` naming the file, the episode id and the field.
    """
    from ..fileio import read_json

    p = Path(path)
    data = read_json(p)
    if isinstance(data, list):
        raw_eps = data
    elif isinstance(data, dict) and isinstance(data.get("episodes"), list):
        raw_eps = data["episodes"]
    else:
        raise DataError("not a VLN-CE episode file (no 'episodes' list)", where=str(p),
                        fix='the file must hold {"episodes": [...]} (DESIGN §4.1)')
    sd = Path(scenes_dir) if (scenes_dir is not None and check_scenes is not False) else None
    episodes = [_parse_episode(_Ctx(p, i), raw, sd) for i, raw in enumerate(raw_eps)]
    seen: set[str] = set()
    for i, ep in enumerate(episodes):
        if ep.episode_id in seen:
            raise _Ctx(p, i, ep.episode_id).err("episode_id", "is not unique", "give every episode its own id")
        seen.add(ep.episode_id)
    if gt_path is not None:
        auto = str(gt_path) == "auto"
        gp = gt_path_for(p) if auto else Path(gt_path)
        if gp.exists():
            _attach_gt(gp, read_json(gp), episodes)
        elif not auto:
            raise DataError("ground-truth file not found", where=str(gp),
                            fix="pass the right *_gt.json.gz or gt_path=None")
    return episodes


def load_vocab(path: str | os.PathLike) -> dict | None:
    """The ``instruction_vocab`` of an episode file (None for RxR-CE files, which have none)."""
    from ..fileio import read_json

    data = read_json(path)
    return data.get("instruction_vocab") if isinstance(data, dict) else None


def _ff(v: Any) -> list[float]:
    return [float(x) for x in np.asarray(v, dtype=np.float64).ravel()]


def episode_to_json(ep: Episode, *, int_id: bool) -> dict[str, Any]:
    ins: dict[str, Any] = {"instruction_text": ep.instruction_text}
    if ep.instruction_tokens is not None:
        ins["instruction_tokens"] = [int(t) for t in ep.instruction_tokens]
    if ep.language is not None:
        ins["language"] = ep.language
    ins.update(ep.extra.get("instruction", {}))
    info: dict[str, Any] = {}
    if ep.geodesic_distance is not None:
        info["geodesic_distance"] = float(ep.geodesic_distance)
    info.update(ep.extra.get("info", {}))
    out: dict[str, Any] = {
        "episode_id": int(ep.episode_id) if int_id else ep.episode_id,
        "trajectory_id": ep.trajectory_id, "scene_id": ep.scene_id,
        "start_position": _ff(ep.start_position), "start_rotation": _ff(ep.start_rotation), "info": info,
        "goals": [{"position": _ff(g.position), "radius": float(g.radius)} for g in ep.goals],
        "reference_path": [_ff(p) for p in ep.reference_path], "instruction": ins,
    }
    for k, v in ep.extra.items():
        if k not in ("instruction", "info", "gt"):
            out[k] = v
    return out


def save_episodes(path: str | os.PathLike, episodes: Sequence[Episode], *, instruction_vocab: dict | None = None,
                  gt: bool = True, int_ids: bool | None = None) -> tuple[Path, Path | None]:
    """Write ``path`` (``.json.gz`` or ``.json``) and, with ``gt``, its ``*_gt`` file, atomically.

    ``int_ids=None`` writes integer ids when every id is a number (R2R-CE), strings otherwise.
    Returns ``(episodes_path, gt_path or None)``; gt is written only when an episode has gt.
    """
    from ..fileio import atomic_write_json

    if int_ids is None:
        int_ids = all(str(e.episode_id).lstrip("-").isdigit() for e in episodes) and bool(episodes)
    doc: dict[str, Any] = {"episodes": [episode_to_json(e, int_id=int_ids) for e in episodes]}
    if instruction_vocab is not None:
        doc["instruction_vocab"] = instruction_vocab
    p = atomic_write_json(path, doc, indent=None)
    gp = None
    if gt and any(e.gt_actions is not None or e.gt_locations is not None for e in episodes):
        table: dict[str, Any] = {}
        for e in episodes:
            if e.gt_actions is None and e.gt_locations is None:
                continue
            rec: dict[str, Any] = {}
            if e.gt_actions is not None:
                rec["actions"] = [int(a) for a in e.gt_actions]
            if e.gt_locations is not None:
                rec["locations"] = [_ff(q) for q in e.gt_locations]
            rec.update(e.extra.get("gt", {}))
            table[str(e.episode_id)] = rec
        gp = atomic_write_json(gt_path_for(p), table, indent=None)
    return p, gp
