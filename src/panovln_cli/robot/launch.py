"""Assembly of the three ``serve-robot`` modes from a config (no click here; the CLI calls these).

* server: the policy (reference by name or a checkpoint) behind ``create_app``. The ``oracle``
  needs the simulator state, which the server never receives: with ``episode_id`` it is bound to
  that episode's scene through :class:`~.tracked_policy.SimTrackedPolicy` (dead reckoning on the
  executed actions), which pairs with a ``--sim --episode`` client on the same benchmark.
* sim: a :class:`~.sim_robot.SimRobot` on the episode's scene; success / NE come from the
  simulator unless the operator's values are given.
* go2: the Unitree Go2 with the panoramic camera.

Both trial modes take ``rerun=FILE.rrd``: the trial is recorded live for the Rerun viewer
(:mod:`.trial_rerun`; the optional ``rerun-sdk``) — on the scene's top-down map for ``sim``, in
the odometry plane for ``go2``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..errors import ConfigError, DataError
from .client import Judge, TrialResult, run_trial

TRIAL_FILE = "TRIAL.jsonl"


def find_episode(cfg: Any, episode_id: str) -> tuple[Any, str | None]:
    from ..bench import load_episodes

    episodes, scenes_dir = load_episodes(cfg.model_copy(update={"bench": cfg.bench.model_copy(
        update={"episodes": None})}))
    for ep in episodes:
        if str(ep.episode_id) == str(episode_id):
            return ep, scenes_dir
    ids = ", ".join(str(e.episode_id) for e in episodes[:10])
    raise DataError(f"episode {episode_id!r} is not in the {cfg.bench.name} {cfg.bench.split} split",
                    where=f"bench.{cfg.bench.name}/{cfg.bench.split}",
                    fix=f"use one of its ids (first: {ids}{', ...' if len(episodes) > 10 else ''})")


def build_server_policy(cfg: Any, episode_id: str | None = None) -> tuple[Any, str]:
    """The policy to serve and its model id."""
    from ..policy.base import build_policy
    from ..sim.base import build_simulator
    from .service import default_model_id
    from .tracked_policy import SimTrackedPolicy

    policy = build_policy(cfg)
    if getattr(policy, "needs_depth", False):
        raise ConfigError("this policy's geometry encoder reads the simulator's depth, which a robot's RGB camera "
                          "never sends", where="policy.geometry.encoder: depth",
                          fix="estimate the range from RGB: --set policy.geometry.range_from_rgb="
                              "checkpoints/panovggt-tiny-depth/panovggt-tiny-depth.safetensors (the pretrained "
                              "tiny PanoVGGT's range head), or serve a policy with an RGB geometry encoder "
                              "(smoke/train-tiny-panovggt) or without geometry")
    model_id = (f"panovln:{Path(cfg.policy.checkpoint).name}" if cfg.policy.checkpoint
                else default_model_id(policy))
    if cfg.policy.name == "oracle":
        if episode_id is None:
            raise ConfigError("the oracle policy plans from the simulator state, which a robot server never "
                              "receives", where="--policy oracle",
                              fix="bind it to one benchmark episode with --episode ID (and run the client with "
                                  "--sim --episode ID), or serve an image-based policy (--checkpoint DIR, "
                                  "--policy forward|random)")
        episode, scenes_dir = find_episode(cfg, episode_id)
        policy = SimTrackedPolicy(policy, build_simulator(cfg.sim, scenes_dir), episode)
        model_id = f"oracle@{episode.episode_id}"
    return policy, model_id


def build_server_app(cfg: Any, episode_id: str | None = None, token: str | None = None) -> tuple[Any, str]:
    from .server import create_app

    policy, model_id = build_server_policy(cfg, episode_id)
    return create_app(policy, cfg, model_id=model_id, token=token), model_id


def _judge(success: bool | None, ne: float | None, fallback: Callable[[TrialResult], tuple] | None) -> Judge:
    def judge(res: TrialResult) -> tuple[bool | None, float | None]:
        s, d = (None, None) if fallback is None else fallback(res)
        return (success if success is not None else s), (ne if ne is not None else d)

    return judge


def check_out_dir(out: str | Path) -> Path:
    out = Path(out)
    if (out / TRIAL_FILE).exists():
        raise DataError(f"{out / TRIAL_FILE} already holds a trial", where=str(out),
                        fix="pass a new --out directory per trial (logs are append-only and never mixed)")
    return out


def _recorded_trial(recording: Any, robot: Any, cfg: Any, instruction: str, out: str | Path, *,
                    server_url: str | None, token: str | None, **kw: Any) -> TrialResult:
    """``run_trial`` with the robot and its plan client wrapped for a live Rerun recording."""
    from .plan_client import PlanClient

    rc = cfg.robot
    client = PlanClient(server_url or rc.server_url, timeout_s=rc.request_timeout_s, token=token,
                        delay_s=rc.sim_network_delay_s if getattr(robot, "simulated", False) else 0.0)
    try:
        rec_robot, rec_client = recording.wrap(robot, client)
        res = run_trial(rec_robot, cfg, instruction, out, server_url=server_url, token=token, client=rec_client,
                        **kw)
    finally:
        client.close()
    recording.end(res)
    return res


def _check_rerun(rerun: str | Path | None) -> None:
    if rerun is not None:
        from ..replay.rerun_log import import_rerun

        import_rerun("--rerun trial recordings")  # a missing extra fails before the robot moves


def run_sim_trial(cfg: Any, episode_id: str, out: str | Path, *, instruction: str | None = None,
                  setting: str | None = None, asynchronous: bool | None = None, server_url: str | None = None,
                  token: str | None = None, success: bool | None = None, ne: float | None = None,
                  rerun: str | Path | None = None) -> TrialResult:
    from ..sim.base import build_simulator
    from .sim_robot import SimRobot

    _check_rerun(rerun)
    episode, scenes_dir = find_episode(cfg, episode_id)
    sim = build_simulator(cfg.sim, scenes_dir)
    from ..policy.geometry_inputs import current_render_size, render_height

    # rendered at the size the policy wants (an RGB geometry encoder's input), as evaluation renders
    robot = SimRobot(sim, cfg, episode, erp_height=render_height(cfg.sim.erp_height, current_render_size(cfg.policy)))
    recording = None
    try:
        instruction = instruction or episode.instruction_text
        fields = {"episode_id": str(episode.episode_id), "scene_id": episode.scene_id,
                  "goal": [float(v) for v in episode.goal_position],
                  "geodesic_distance": float(episode.geodesic_distance or 0.0)}
        kw = {"setting": setting or cfg.robot.setting or "Simulated", "asynchronous": asynchronous,
              "judge": _judge(success, ne, lambda r: robot.outcome(r.stop_called)), "server_url": server_url,
              "token": token, "start_fields": fields, "name": TRIAL_FILE}
        if rerun is None:
            return run_trial(robot, cfg, instruction, out, **kw)
        from .trial_rerun import open_trial_recording

        recording = open_trial_recording(rerun, instruction=instruction, tdmap=sim.topdown_map(),
                                         reference=list(episode.reference_locations), goal=episode.goal_position,
                                         success_radius=float(cfg.eval.success_distance_m),
                                         name=f"sim trial · episode {episode.episode_id}")
        return _recorded_trial(recording, robot, cfg, instruction, out, **kw)
    finally:
        if recording is not None:
            recording.recorder.close()  # no-op after a normal end
        robot.close()
        sim.close()


def run_go2_trial(cfg: Any, instruction: str, out: str | Path, *, setting: str | None = None,
                  asynchronous: bool | None = None, server_url: str | None = None, token: str | None = None,
                  success: bool | None = None, ne: float | None = None,
                  ask: Callable[[TrialResult], tuple] | None = None, rerun: str | Path | None = None) -> TrialResult:
    from .go2 import Go2Robot

    _check_rerun(rerun)
    robot = Go2Robot(cfg)
    recording = None
    try:
        kw = {"setting": setting, "asynchronous": asynchronous,
              "judge": _judge(success, ne, ask if (success is None or ne is None) else None),
              "server_url": server_url, "token": token, "name": TRIAL_FILE,
              "start_fields": {"odometry_frame": "go2 odom: x forward, y left, z up (at power-on)"}}
        if rerun is None:
            return run_trial(robot, cfg, instruction, out, **kw)
        from .trial_rerun import open_trial_recording

        recording = open_trial_recording(rerun, instruction=instruction, up="z", name="go2 trial")
        return _recorded_trial(recording, robot, cfg, instruction, out, **kw)
    finally:
        if recording is not None:
            recording.recorder.close()
        robot.close()
