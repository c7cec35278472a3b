"""Ground truth of an episode rolled out in a simulator (the shortest-path follower), on any backend."""

from __future__ import annotations

from typing import Any

import numpy as np

from .format import Episode


def shortest_path_gt(sim: Any, episode: Episode, **kw: Any) -> tuple[list[int], list[np.ndarray]]:
    """Ground-truth ``actions`` (ending with stop) and ``locations`` (the start, then one per action)
    of the shortest-path follower (``sim/follower.py``) from the episode's start to its goal, on any
    backend. Loads the episode's scene when another one is loaded; ``kw`` go to the follower
    (``max_steps``, ``stop_radius``)."""
    from ..sim.base import AgentState
    from ..sim.follower import shortest_path_actions

    if sim.scene_id != episode.scene_id:
        sim.load_scene(episode.scene_id)
    start = AgentState(np.asarray(episode.start_position, dtype=np.float64),
                       np.asarray(episode.start_rotation, dtype=np.float64))
    actions, locations = shortest_path_actions(sim, start, episode.goal_position, **kw)
    return [int(a) for a in actions], [np.asarray(p, dtype=np.float64) for p in locations]
