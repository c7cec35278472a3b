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
    from .sample_poses import sampled_trajectories

    samples = list(samples)
    rooms: dict[tuple[str, str], list[dict]] = {}
    labels: dict[LabelKey, float] = {}
    for tr in sampled_trajectories(list(episodes), samples, sim_cfg, default_scenes_dir):
        ep = tr.episode
        if (tr.scenes_dir, ep.scene_id) not in rooms:
            rooms[(tr.scenes_dir, ep.scene_id)] = sidecar_rooms(tr.scenes_dir, ep.scene_id)
        rr = rooms[(tr.scenes_dir, ep.scene_id)]
        goal = ep.goal_position
        goal_room = room_at(rr, float(goal[0]), float(goal[2]))
        for i in tr.indices:
            step = int(samples[i].step)
            pos = tr.poses[step][0]
            here = room_at(rr, float(pos[0]), float(pos[2]))
            labels[(ep.scene_id, str(ep.episode_id), step)] = float(goal_room is not None and here == goal_room)
    return labels


def goal_room_loss(logit: Any, target: Any) -> Any:
    """Binary cross entropy of the goal-room logits against 0/1 labels, NaN labels left out (0 with the
    graph kept when none is labelled, as DDP needs every rank to backprop)."""
    import torch

    keep = ~torch.isnan(target)
    if not bool(keep.any()):
        return logit.sum() * 0.0
    return torch.nn.functional.binary_cross_entropy_with_logits(logit[keep].float(), target[keep].float())
