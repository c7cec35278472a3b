"""The trajectories behind a list of training samples, one at a time, with their replayed poses: what the
per-state labellers (goal-room labels, stop-region labels) share.

Samples are grouped by (scene, episode); the trajectories come in the order of their scenes folder and
scene, so each simulator switches scenes rarely. Poses are the recorded locations where a trajectory has
them, else a replay of its actions in that folder's simulator (``frames.trajectory_poses``)."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import DataError
from .samples import SCENES_DIR_KEY


@dataclass
class SampledTrajectory:
    episode: Any
    scenes_dir: str
    sim: Any  # the folder's simulator; None when it was not needed (recorded locations, need_sim False)
    poses: list[tuple[np.ndarray, float]]  # (position, heading) of every state
    indices: list[int]  # the positions of this trajectory's samples in the samples list


def sampled_trajectories(episodes: Sequence[Any], samples: Sequence[Any], sim_cfg: Any,
                         default_scenes_dir: str | None = None, *,
                         need_sim: bool = False) -> Iterator[SampledTrajectory]:
    """Every trajectory that has samples, with its poses; ``need_sim``: open the simulator for every
    trajectory (the caller queries it, e.g. for geodesic distances), not only to replay. A sample of an
    unknown episode, or of a state the trajectory does not have, is a :class:`DataError`."""
    from ..sim.base import SimulatorPerScenesDir
    from .frames import trajectory_poses

    wanted: dict[tuple[str, str], list[int]] = {}
    for i, s in enumerate(samples):
        wanted.setdefault((s.scene_id, str(s.episode_id)), []).append(i)
    by_key = {(e.scene_id, str(e.episode_id)): e for e in episodes}
    missing = sorted(set(wanted) - set(by_key))
    if missing:
        raise DataError(f"{len(missing)} training samples' episodes are unknown (first: {missing[0]})",
                        where="training samples")
    order = sorted(wanted, key=lambda k: (str(by_key[k].extra.get(SCENES_DIR_KEY, default_scenes_dir)), k[0]))
    with SimulatorPerScenesDir(sim_cfg) as sims:
        for key in order:
            ep = by_key[key]
            scenes_dir = str(ep.extra.get(SCENES_DIR_KEY, default_scenes_dir or sim_cfg.scenes_dir))
            locs, acts = ep.gt_locations, ep.gt_actions or []
            replay = not (locs is not None and len(locs) >= len(acts))  # else the recorded locations serve
            sim = sims.get(scenes_dir) if (replay or need_sim) else None
            poses = trajectory_poses(ep, sim if replay else None)
            for i in wanted[key]:
                if not 0 <= int(samples[i].step) < len(poses):
                    raise DataError(f"episode {key} has no state {samples[i].step}", where="training samples")
            yield SampledTrajectory(ep, scenes_dir, sim, poses, wanted[key])
