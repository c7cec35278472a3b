"""Stop-region labels (``train.stop_radius_m``): the expert stops as soon as it is that close to the goal.

The shortest-path expert stops within 0.25 m of the goal (``sim.follower.DEFAULT_GOAL_RADIUS_M``) while an
episode succeeds within 3 m, so every state between the two is labelled "keep walking" and a policy
learns to stop at one exact spot. The shipped navigator's measured weakness is there: it comes within
3 m of the goal in 50–62% of val_dev episodes but stops there far less often (stop recall 54–70%).

With ``train.stop_radius_m = r`` every sample's H-action target is cut at the first state of its own
future (the trajectory it was recorded on, while the target follows that trajectory's actions) whose
geodesic distance to the goal is at most ``r``: a ``stop`` is put there and the rest is stop-padded,
the target an expert that stops within ``r`` would give. Samples whose state already lies within ``r``
become all-stop. Expert, recovery and DAgger samples are relabelled alike; states, frames and the
number of samples do not change. Positions come from replaying each trajectory
(``frames.trajectory_poses``), distances from the simulator's geodesic field. Off (None) in every preset.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

from ..actions import STOP, pad_with_stop
from ..errors import ConfigError


def check_stop_radius(cfg: Any) -> None:
    r = cfg.train.stop_radius_m
    if r is not None and r >= cfg.eval.success_distance_m:
        raise ConfigError(f"train.stop_radius_m {r:g} is not inside the success distance "
                          f"{cfg.eval.success_distance_m:g} m: the expert would stop where episodes fail",
                          where="train.stop_radius_m", fix="use a radius below eval.success_distance_m, e.g. 1.5")


def cut_target(target: Sequence[int], future_actions: Sequence[int], distances: Sequence[float],
               radius: float) -> tuple[int, ...]:
    """``target`` cut at its first state within ``radius``: ``distances[j]`` is the geodesic distance of the
    state after the target's first ``j`` actions, known while they equal ``future_actions`` (the
    trajectory's own next actions)."""
    h = len(target)
    for j in range(h):
        if j >= len(distances):
            break
        if distances[j] <= radius:
            return tuple(pad_with_stop(list(target[:j]) + [STOP], h))
        if target[j] == STOP or j >= len(future_actions) or target[j] != future_actions[j]:
            break  # the target leaves the recorded trajectory (or stops): its later states are unknown
    return tuple(target)


def relabel_stop_region(episodes: Sequence[Any], samples: Sequence[Any], sim_cfg: Any, radius: float,
                        default_scenes_dir: str | None = None) -> tuple[list[Any], dict[str, int]]:
    """``samples`` with :func:`cut_target` targets, in order, and counts (samples changed, all-stop)."""
    from .sample_poses import sampled_trajectories

    out = list(samples)
    changed = all_stop = 0
    for tr in sampled_trajectories(episodes, samples, sim_cfg, default_scenes_dir, need_sim=True):
        ep, sim, poses = tr.episode, tr.sim, tr.poses
        if sim.scene_id != ep.scene_id:
            sim.load_scene(ep.scene_id)
        steps = {int(samples[i].step) + j for i in tr.indices for j in range(len(samples[i].target))}
        dist = {t: float(sim.geodesic_distance(poses[t][0], ep.goal_position))
                for t in sorted(steps) if t < len(poses)}
        acts = [int(a) for a in (ep.gt_actions or [])]
        for i in tr.indices:
            s = samples[i]
            t, h = int(s.step), len(s.target)
            distances = [dist[t + j] for j in range(min(h, len(poses) - t))]
            new = cut_target(s.target, acts[t:t + h], distances, radius)
            if new != tuple(s.target):
                out[i] = dataclasses.replace(s, target=new)
                changed += 1
                all_stop += int(new[0] == STOP)
    return out, {"changed": changed, "first_action_stop": all_stop, "samples": len(out)}
