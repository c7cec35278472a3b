"""Labels of the auxiliary goal-room loss (``policy.goal_room_head``, ``train.goal_room_weight``).

A training state is labelled 1 when the agent stands inside the room that holds its episode's goal
(the room rectangles of the house sidecar beside the ``.glb``), else 0. The stopping diagnostic
(``benchmarks/stop_rooms.py``) motivates it: the shipped policy's wrong stops fall in a room of another
type than the goal's in 90% of val_dev episodes, so it has not learnt which room the instruction ends
in; this signal labels every state, where the stop label marks one or two per route.

The poses come from replaying each trajectory's actions in the simulator (``frames.trajectory_poses``,
the path the frame cache renders), so expert, recovery and DAgger states are labelled alike.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from ..errors import DataError
from .samples import SCENES_DIR_KEY

LabelKey = tuple[str, str, int]  # (scene_id, episode_id, step)


def room_at(rooms: Sequence[dict], x: float, z: float, eps: float = 1e-3) -> int | None:
    """The id of the sidecar room whose rectangle holds (x, z); None in a doorway or outside."""
    for room in rooms:
        xs = [p[0] for p in room["polygon"]]
        zs = [p[1] for p in room["polygon"]]
        if min(xs) - eps <= x <= max(xs) + eps and min(zs) - eps <= z <= max(zs) + eps:
            return int(room["id"])
    return None


def sidecar_rooms(scenes_dir: str | None, scene_id: str) -> list[dict]:
    """The room list of a scene's sidecar; a clear error for scenes without one (not a synthetic house)."""
    from ..sim.base import resolve_scene_path
    from ..sim.procgen import load_sidecar

    side = Path(resolve_scene_path(scene_id, scenes_dir)).with_suffix(".json")
    if not side.is_file():
        raise DataError(f"train.goal_room_weight > 0 needs the house sidecar {side.name} beside the scene "
                        "(room rectangles), which only synthetic houses have", where=str(side),
                        fix="train on synthetic houses, or set train.goal_room_weight=0")
    return list(load_sidecar(side)["rooms"])


def goal_room_labels(episodes: Iterable[Any], samples: Iterable[Any], sim_cfg: Any,
                     default_scenes_dir: str | None = None) -> dict[LabelKey, float]:
    """``{(scene_id, episode_id, step): 1.0 | 0.0}`` for every sample whose episode is in ``episodes``."""
    from ..sim.base import SimulatorPerScenesDir
    from .frames import trajectory_poses

    wanted: dict[tuple[str, str], set[int]] = {}
    for s in samples:
        wanted.setdefault((s.scene_id, str(s.episode_id)), set()).add(int(s.step))
    by_key = {(e.scene_id, str(e.episode_id)): e for e in episodes}
    missing = sorted(set(wanted) - set(by_key))
    if missing:
        raise DataError(f"{len(missing)} training samples' episodes are unknown (first: {missing[0]})",
                        where="training samples")
    rooms: dict[tuple[str, str], list[dict]] = {}
    labels: dict[LabelKey, float] = {}
    order = sorted(wanted, key=lambda k: (str(by_key[k].extra.get(SCENES_DIR_KEY, default_scenes_dir)), k[0]))
    with SimulatorPerScenesDir(sim_cfg) as sims:
        for key in order:
            ep = by_key[key]
            scenes_dir = str(ep.extra.get(SCENES_DIR_KEY, default_scenes_dir or sim_cfg.scenes_dir))
            if (scenes_dir, ep.scene_id) not in rooms:
                rooms[(scenes_dir, ep.scene_id)] = sidecar_rooms(scenes_dir, ep.scene_id)
            rr = rooms[(scenes_dir, ep.scene_id)]
            goal = ep.goal_position
            goal_room = room_at(rr, float(goal[0]), float(goal[2]))
            locs, acts = ep.gt_locations, ep.gt_actions or []
            replay = not (locs is not None and len(locs) >= len(acts))  # else the recorded locations serve
            poses = trajectory_poses(ep, sims.get(scenes_dir) if replay else None)
            for step in wanted[key]:
                if not 0 <= step < len(poses):
                    raise DataError(f"episode {key} has no state {step}", where="training samples")
                pos = poses[step][0]
                here = room_at(rr, float(pos[0]), float(pos[2]))
                labels[(key[0], key[1], step)] = float(goal_room is not None and here == goal_room)
    return labels


def goal_room_loss(logit: Any, target: Any) -> Any:
    """Binary cross entropy of the goal-room logits against 0/1 labels, NaN labels left out (0 with the
    graph kept when none is labelled, as DDP needs every rank to backprop)."""
    import torch

    keep = ~torch.isnan(target)
    if not bool(keep.any()):
        return logit.sum() * 0.0
    return torch.nn.functional.binary_cross_entropy_with_logits(logit[keep].float(), target[keep].float())
