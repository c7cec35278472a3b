"""Serving a reference policy that needs the simulator state (``oracle``) from images alone.

The server never sees the robot's pose, only the step index. ``SimTrackedPolicy`` keeps its own
copy of the episode's simulator and advances it by the actions the robot executed: between two
calls of a session the robot has executed the first ``step - previous step`` actions of the
previous plan (true for the synchronous and the asynchronous client). The simulated robot and
the server's copy run the same deterministic simulator, so the oracle plans from the true pose.
This is how ``serve-robot --server --policy oracle --episode ID`` pairs with ``--sim --episode ID``.
"""

from __future__ import annotations

from typing import Any

from ..actions import ACTION_IDS
from ..policy.base import Plan, PolicyInput


class SimTrackedPolicy:
    needs_observation = False

    def __init__(self, inner: Any, sim: Any, episode: Any):
        self.inner = inner
        self.sim = sim
        self.episode = episode
        self.name = f"{getattr(inner, 'name', 'policy')}@{episode.episode_id}"
        self.horizon = getattr(inner, "horizon", 18)
        self._last: list[str] = []
        self._step = 0

    def reset(self, episode: Any = None, sim: Any = None) -> None:
        ep = self.episode
        if self.sim.scene_id != ep.scene_id:
            self.sim.load_scene(ep.scene_id)
        self.sim.reset(ep.start_position, ep.start_rotation)
        self.inner.reset(ep, self.sim)
        self._last, self._step = [], 0

    def plan(self, inp: PolicyInput) -> Plan:
        advance = inp.step - self._step
        if advance < 0 or advance > len(self._last):
            raise ValueError(f"step {inp.step} cannot be reached from step {self._step} with the last plan "
                             f"of {len(self._last)} actions")
        for a in self._last[:advance]:
            if a != "stop":
                self.sim.step(ACTION_IDS[a])
        self._step = inp.step
        state = self.sim.get_state()
        plan = self.inner.plan(PolicyInput(inp.instruction, inp.step, inp.observation, inp.history,
                                           episode_id=str(self.episode.episode_id), state=state))
        self._last = list(plan.actions)
        return plan
