"""The episode loop: reset → observe → plan → the strategy picks E → execute → …

Poses are recorded at every step; observations are rendered only where they are used (the current
frame at each replan when the policy looks at it, history frames when the policy samples them
through :class:`SimFrameHistory`, which also memoises frames by exact pose (64 MB per episode): a pose of an
episode is rendered once while its frame is kept). With ``eval.render_on_demand: false`` the observation is
rendered after every step instead (what a habitat-lab style environment does), for comparison.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..actions import STOP
from ..cge import ExecutionStrategy, truncate_at_stop
from ..metrics.nav import episode_metrics
from ..policy.base import Policy, PolicyInput, policy_render_height
from ..rundir import make_record

EMPTY_FRAME = np.zeros((0, 0, 3), dtype=np.uint8)  # observation of policies that do not look


POSE_CACHE_BYTES = 64 << 20  # rendered frames kept per episode by pose (~190 ERPs of 480x240)


def pose_key(state: Any) -> tuple[bytes, bytes] | None:
    """What a frame depends on besides the scene and the render settings: the exact position and
    rotation (``None`` for states without them: no memo)."""
    pos, rot = getattr(state, "position", None), getattr(state, "rotation", None)
    if pos is None or rot is None:
        return None
    return np.asarray(pos, np.float64).tobytes(), np.asarray(rot, np.float64).tobytes()


class SimFrameHistory:
    """FrameHistory over recorded poses: frame ``i`` is rendered on first use, the last few cached.

    Rendering is deterministic in the pose, so frames are also memoised by exact pose
    (:func:`pose_key`, up to ``pose_cache_bytes``): an agent that turns back, stops, or is stuck
    against a wall revisits poses, and the current frame of one call is a history frame of the next;
    no pose of the episode is rendered twice while its frame is kept."""

    def __init__(self, render: Callable[[Any], np.ndarray], states: list, cache_size: int = 16,
                 pose_cache_bytes: int | None = None):
        self._render = render
        self._states = states  # shared with the runner: grows as the agent moves
        self._cache: OrderedDict[int, np.ndarray] = OrderedDict()
        self.cache_size = max(int(cache_size), 1)
        self._poses: OrderedDict[tuple[bytes, bytes], np.ndarray] = OrderedDict()
        self._pose_bytes = 0
        self.pose_cache_bytes = int(POSE_CACHE_BYTES if pose_cache_bytes is None else pose_cache_bytes)
        self.renders = 0

    def __len__(self) -> int:
        return len(self._states)

    def put(self, index: int, frame: np.ndarray) -> None:
        self._cache[index] = frame
        self._cache.move_to_end(index)
        while len(self._cache) > self.cache_size:
            self._cache.popitem(last=False)

    def _by_pose(self, state: Any) -> np.ndarray:
        key = pose_key(state)
        if key is not None and key in self._poses:
            self._poses.move_to_end(key)
            return self._poses[key]
        frame = self._render(state)
        self.renders += 1
        if key is not None and self.pose_cache_bytes > 0:
            self._poses[key] = frame
            self._pose_bytes += frame.nbytes
            while self._pose_bytes > self.pose_cache_bytes and len(self._poses) > 1:
                self._pose_bytes -= self._poses.popitem(last=False)[1].nbytes
        return frame

    def frame(self, index: int) -> np.ndarray:
        n = len(self._states)
        if index < 0:
            index += n
        if not 0 <= index < n:
            raise IndexError(f"history frame {index} outside 0..{n - 1}")
        if index in self._cache:
            self._cache.move_to_end(index)
            return self._cache[index]
        frame = self._by_pose(self._states[index])
        self.put(index, frame)
        return frame


@dataclass
class EpisodeState:
    """One running episode: its trace so far and what the next policy call needs."""

    episode: Any
    goal: Any
    states: list
    geo: list
    history: SimFrameHistory
    t_start: float
    actions: list = field(default_factory=list)
    plans: list = field(default_factory=list)
    collisions: int = 0
    stopped: bool = False
    call: int = 0
    render_s: float = 0.0
    depth_at: tuple[Any, np.ndarray] | None = None  # (pose key, range panorama) cast with its RGB frame


class EpisodeRunner:
    """Runs episodes of one policy with one execution strategy on one simulator.

    An episode is :meth:`start` → (:meth:`policy_input` → the policy plans → :meth:`advance`)… →
    :meth:`finish`; :meth:`run` does that for one episode, :func:`.batched.run_batched` for several
    episodes at once on the same simulator (each operation first puts the simulator in its episode's
    scene and pose, so episodes never see each other's state).
    """

    def __init__(self, sim: Any, policy: Policy, strategy: ExecutionStrategy, cfg: Any):
        self.sim = sim
        self.policy = policy
        self.strategy = strategy
        self.cfg = cfg
        self.max_steps = int(cfg.eval.max_steps)
        self.on_demand = bool(cfg.eval.render_on_demand)
        # panoramas at sim.erp_height, or at the size the policy declares (its geometry encoder's
        # input, 1036x518); the policy downsizes its VLM images from the same render
        self.erp_height = policy_render_height(policy, cfg.sim.erp_height)
        # a depth-reading policy's range panorama comes from the same ray cast as its RGB frame
        self.depth_with_rgb = bool(getattr(policy, "needs_depth", False) and cfg.policy.observation != "perspective"
                                   and self.erp_height == int(cfg.sim.erp_height))
        self.render_s = 0.0
        self._bound: EpisodeState | None = None  # the episode the simulator is set up for

    # -- observations ----------------------------------------------------------------------------
    def render(self, state: Any) -> np.ndarray:
        t0 = time.perf_counter()
        pc, sc = self.cfg.policy, self.cfg.sim
        if pc.observation == "perspective":
            obs = self.sim.render_perspective(pc.perspective_hfov_deg, sc.perspective_width, sc.perspective_height,
                                              depth=False, state=state)
        else:
            obs = self.sim.render_erp(self.erp_height, depth=False, state=state)
        self.render_s += time.perf_counter() - t0
        return obs.rgb

    def render_rgb_depth(self, state: Any) -> tuple[np.ndarray, np.ndarray]:
        """RGB and range panoramas at ``state`` from one ray cast (the same pixels as two renders)."""
        t0 = time.perf_counter()
        obs = self.sim.render_erp(self.erp_height, depth=True, state=state)
        self.render_s += time.perf_counter() - t0
        return obs.rgb, obs.depth

    def render_depth(self, state: Any) -> np.ndarray:
        """The range panorama at ``state`` (policies whose geometry encoder is ``depth``)."""
        t0 = time.perf_counter()
        obs = self.sim.render_erp(self.cfg.sim.erp_height, depth=True, state=state)
        self.render_s += time.perf_counter() - t0
        return obs.depth

    # -- the simulator for one of several episodes ---------------------------------------------------
    def bind(self, es: EpisodeState) -> None:
        """Put the simulator in ``es``'s scene and latest pose (a no-op when it already is)."""
        if self._bound is es and self.sim.scene_id == es.episode.scene_id:
            return
        if self.sim.scene_id != es.episode.scene_id:
            self.sim.load_scene(es.episode.scene_id)
        self.sim.set_state(es.states[-1])
        self._bound = es

    def _render_for(self, es: EpisodeState) -> Callable[[Any], np.ndarray]:
        def render(state: Any) -> np.ndarray:
            if self.sim.scene_id != es.episode.scene_id:
                self.bind(es)
            before = self.render_s
            if self.depth_with_rgb:
                frame, depth = self.render_rgb_depth(state)
                es.depth_at = (pose_key(state), depth)
            else:
                frame = self.render(state)
            es.render_s += self.render_s - before
            return frame
        return render

    # -- one episode -----------------------------------------------------------------------------
    def _goal_target(self, episode: Any) -> Any:
        goals = [np.asarray(g.position, dtype=np.float64) for g in episode.goals]
        return goals[0] if len(goals) == 1 else goals

    def start(self, episode: Any) -> EpisodeState:
        sim = self.sim
        t_start = time.perf_counter()
        if sim.scene_id != episode.scene_id:
            sim.load_scene(episode.scene_id)
        state = sim.reset(episode.start_position, episode.start_rotation)
        self.policy.reset(episode=episode, sim=sim)
        goal = self._goal_target(episode)
        states = [state]
        cache = self.cfg.eval.history_cache_frames
        if not self.on_demand:
            cache = max(cache, int(self.cfg.policy.history_window) + 1)
        es = EpisodeState(episode, goal, states, [float(sim.geodesic_distance(state.position, goal))],
                          SimFrameHistory(lambda s: EMPTY_FRAME, states, cache), t_start)
        es.history._render = self._render_for(es)
        self._bound = es
        if not self.on_demand:
            es.history.put(0, self.render_state(es, state))
            es.history.renders += 1
        return es

    def render_state(self, es: EpisodeState, state: Any) -> np.ndarray:
        return es.history._render(state)

    def done(self, es: EpisodeState) -> bool:
        return es.stopped or len(es.actions) >= self.max_steps

    def policy_input(self, es: EpisodeState) -> PolicyInput:
        """The next call's input (renders the current frame / depth where the policy uses them)."""
        self.bind(es)
        if self.policy.needs_observation or not self.on_demand:
            obs = es.history.frame(len(es.states) - 1)
        else:
            obs = EMPTY_FRAME
        depth = None
        if getattr(self.policy, "needs_depth", False):
            key = pose_key(es.states[-1])
            if es.depth_at is not None and key is not None and es.depth_at[0] == key:
                depth = es.depth_at[1]  # cast with the current frame just now
            else:
                before = self.render_s
                depth = self.render_depth(es.states[-1])
                es.render_s += self.render_s - before
        return PolicyInput(instruction=es.episode.instruction_text, step=len(es.actions), observation=obs,
                           history=es.history, episode_id=str(es.episode.episode_id), state=es.states[-1],
                           depth=depth)

    def advance(self, es: EpisodeState, plan: Any, latency: float) -> None:
        """Execute the prefix of ``plan`` the strategy picks (cut at a stop and at the step limit)."""
        self.bind(es)
        sim = self.sim
        u = plan.uncertainty
        chosen = int(self.strategy.select(u, key=(str(es.episode.episode_id), es.call)))
        n = truncate_at_stop(plan.actions, chosen)
        n = min(n, self.max_steps - len(es.actions))
        executed = 0
        for a in plan.ids[:n]:
            res = sim.step(int(a))
            executed += 1
            es.actions.append(int(a))
            es.collisions += int(bool(res.collided))
            es.states.append(res.state)
            es.geo.append(float(sim.geodesic_distance(res.state.position, es.goal)))
            if not self.on_demand:
                es.history.put(len(es.states) - 1, self.render_state(es, res.state))
                es.history.renders += 1
            if a == STOP:
                es.stopped = True
                break
        rec = {"step": len(es.actions) - executed, "actions": list(plan.actions),
               "uncertainty": [float(x) for x in u], "selected": chosen, "executed": executed,
               "latency_s": float(latency)}
        if "goal_room_p" in plan.info:  # policy.stop_verifier's estimate at this call
            rec["goal_room_p"] = float(plan.info["goal_room_p"])
        if "stop_q" in plan.info:  # the navigator's q(stop) at the first position (offline stop analyses)
            rec["stop_q"] = float(plan.info["stop_q"])
        es.plans.append(rec)
        es.call += 1

    def finish(self, es: EpisodeState) -> dict:
        episode = es.episode
        positions = [np.asarray(s.position, dtype=np.float64) for s in es.states]
        metrics = episode_metrics(positions, es.geo, episode.reference_locations, es.stopped, actions=es.actions,
                                  plans=es.plans, success_distance=self.cfg.eval.success_distance_m,
                                  dtw=self.cfg.eval.dtw)
        if self._bound is es:
            self._bound = None
        return make_record(
            episode=episode, positions=positions, rotations=[np.asarray(s.rotation) for s in es.states],
            geodesic_to_goal=es.geo, actions=es.actions, stop_called=es.stopped, plans=es.plans, metrics=metrics,
            extra={"collisions": es.collisions, "renders": es.history.renders, "render_s": es.render_s,
                   "elapsed_s": time.perf_counter() - es.t_start, "policy": self.policy.name,
                   "strategy": self.strategy.name},
        )

    def run(self, episode: Any) -> dict:
        self.render_s = 0.0
        es = self.start(episode)
        while not self.done(es):
            inp = self.policy_input(es)
            t0 = time.perf_counter()
            plan = self.policy.plan(inp)
            latency = plan.latency_s if plan.latency_s > 0 else time.perf_counter() - t0
            self.advance(es, plan, latency)
        return self.finish(es)


def run_episodes(runner: EpisodeRunner, episodes: Sequence[Any], write: Callable[[dict], None],
                 progress: Callable[[dict], None] | None = None, batch: int = 1) -> int:
    """Run ``episodes``, handing each record to ``write`` as soon as it is finished; ``batch > 1``
    advances that many episodes at once with batched policy calls (:func:`.batched.run_batched`)."""
    if batch > 1 and len(episodes) > 1:
        from .batched import run_batched

        return run_batched(runner, episodes, write, progress, batch)
    n = 0
    for ep in episodes:
        rec = runner.run(ep)
        write(rec)
        n += 1
        if progress is not None:
            progress(rec)
    return n
