"""Recovery states (DART-style noise injection): expert roll-outs perturbed by bursts of random actions.

Behaviour cloning only sees states on the expert's path; a learned policy that drifts (faces a
wall, overshoots a door) reaches states with no label and stays there. Here each training
episode is rolled out ``train.recovery_rollouts`` times by the shortest-path expert, but at every
step, with probability ``train.recovery_noise``, a burst of 1 … ``train.recovery_burst`` random
moves (forward / left / right with probabilities ``RANDOM_MOVE_P``) is executed instead; after a
burst the expert replans from where the agent is. The visited states are labelled like DAgger's
(``dagger.label_rollout``: the expert's next H actions from that state toward the goal), at the
data sampling rule's states plus the state right after every burst (the recovery decision).

No policy is involved, so this is cheap: simulator steps and the follower only. Every draw is
seeded by (``train.seed``, episode, roll-out). Pseudo-episodes are named ``ID@recoveryK``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..actions import FORWARD, LEFT, RIGHT, STOP
from ..sampling import stable_seed
from .dagger import label_rollout
from .samples import SCENES_DIR_KEY, TrainSample

RANDOM_MOVES = (FORWARD, LEFT, RIGHT)
RANDOM_MOVE_P = (0.5, 0.25, 0.25)  # forward-heavy: bursts drive into walls and past doors
SOURCE = "recovery"


def noisy_expert_rollout(sim: Any, episode: Any, rng: np.random.Generator, *, noise: float, burst: int,
                         max_steps: int) -> tuple[dict, list[int]]:
    """One perturbed expert roll-out: ``{"actions", "positions", "rotations"}`` (positions and
    rotations after reset and after every action) and the states that end a burst."""
    from ..sim.follower import shortest_path_actions

    goal = np.asarray(episode.goal_position, dtype=np.float64)
    if sim.scene_id != episode.scene_id:
        sim.load_scene(episode.scene_id)
    state = sim.reset(episode.start_position, episode.start_rotation)
    actions: list[int] = []
    positions = [np.asarray(state.position, dtype=np.float64).tolist()]
    rotations = [np.asarray(state.rotation, dtype=np.float64).tolist()]
    after_burst: list[int] = []
    plan: list[int] = []
    left = 0  # random moves still to make in the current burst
    while len(actions) < max_steps:
        if left == 0 and rng.random() < noise:
            left = int(rng.integers(1, burst + 1))
        if left > 0:
            a = int(rng.choice(RANDOM_MOVES, p=RANDOM_MOVE_P))
            left -= 1
            plan = []
            if left == 0:
                after_burst.append(len(actions) + 1)
        else:
            if not plan:
                plan = [int(x) for x in shortest_path_actions(sim, state, goal,
                                                              max_steps=max_steps - len(actions))[0]]
                if not plan:
                    plan = [STOP]
            a = plan.pop(0)
        res = sim.step(a)
        state = res.state
        actions.append(a)
        positions.append(np.asarray(state.position, dtype=np.float64).tolist())
        rotations.append(np.asarray(state.rotation, dtype=np.float64).tolist())
        if a == STOP:
            break
    return {"actions": actions, "positions": positions, "rotations": rotations}, after_burst


def recovery_samples(cfg: Any, episodes: list[Any], progress: Callable[[int, int, str], None] | None = None,
                     rank: int = 0, world_size: int = 1, workers: int = 1) -> tuple[list[Any], list[TrainSample]]:
    """Pseudo-episodes and labelled samples of ``train.recovery_rollouts`` noisy roll-outs per episode.

    ``workers`` > 1: the episodes are rolled out in a pool of that many processes (:mod:`.prep_pool`),
    in chunks whose results are put back in episode order (the same output as one process)."""
    from ..sim.base import SimulatorPerScenesDir

    n = int(cfg.train.recovery_rollouts)
    pool = [e for e in episodes if e.gt_actions][rank::world_size]
    if n <= 0 or not pool:
        return [], []
    total = len(pool) * n
    if workers > 1 and len(pool) > 1:
        from . import prep_pool

        chunks = prep_pool.chunked(pool, [1] * len(pool), max(1, min(RECOVERY_CHUNK_EPISODES, len(pool) // (4 * workers))))
        results: dict[int, tuple[list[Any], list[TrainSample]]] = {}

        def finished(i: int, res: tuple[list[Any], list[TrainSample]]) -> None:
            results[i] = res
            if progress:
                progress(sum(len(r[0]) for r in results.values()), total, "recovery roll-outs")

        prep_pool.run_chunks(_rollout_chunk, [(cfg, c) for c in chunks], workers, cfg.sim, finished)
        return ([e for i in range(len(chunks)) for e in results[i][0]],
                [s for i in range(len(chunks)) for s in results[i][1]])
    with SimulatorPerScenesDir(cfg.sim) as sims:
        return _rollout_episodes(cfg, pool, sims, progress, total)


RECOVERY_CHUNK_EPISODES = 10  # episodes per pool task


def _rollout_episodes(cfg: Any, pool: list[Any], sims: Any, progress: Callable[[int, int, str], None] | None = None,
                      total: int = 0) -> tuple[list[Any], list[TrainSample]]:
    t = cfg.train
    new_eps: list[Any] = []
    new_samples: list[TrainSample] = []
    for ep in pool:
        sim = sims.get(str(ep.extra.get(SCENES_DIR_KEY, cfg.sim.scenes_dir)))
        for k in range(1, int(t.recovery_rollouts) + 1):
            rng = np.random.default_rng(stable_seed(int(t.seed), ("recovery", str(ep.episode_id), k)))
            rec, after = noisy_expert_rollout(sim, ep, rng, noise=float(t.recovery_noise),
                                              burst=int(t.recovery_burst), max_steps=int(cfg.eval.max_steps))
            pe, samples = label_rollout(sim, ep, rec, cfg, k, source=SOURCE, extra_states=after)
            new_eps.append(pe)
            new_samples.extend(samples)
            if progress:
                progress(len(new_eps), total, "recovery roll-outs")
    return new_eps, new_samples


def _rollout_chunk(cfg: Any, pool: list[Any]) -> tuple[list[Any], list[TrainSample]]:
    """One pool task of :func:`recovery_samples`, with this worker's simulators."""
    from .prep_pool import worker_sims

    return _rollout_episodes(cfg, pool, worker_sims())


RECOVERY_FILE = "recovery.rank{rank}.json"


def recovery_key(cfg: Any, episodes: list[Any], world_size: int) -> dict[str, Any]:
    """What the recovery roll-outs depend on (a file with another key is rolled out again)."""
    t = cfg.train
    return {"rollouts": t.recovery_rollouts, "noise": t.recovery_noise, "burst": t.recovery_burst,
            "seed": t.seed, "max_steps": cfg.eval.max_steps, "episodes": len(episodes), "world_size": world_size,
            "data": cfg.data.model_dump(mode="json"), "horizon": cfg.policy.horizon,
            "history": [cfg.policy.history_max_frames, cfg.policy.history_window, cfg.policy.history_sampling]}


def write_recovery_shard(cfg: Any, episodes: list[Any], out: Any, rank: int, world_size: int,
                         progress: Callable[[int, int, str], None] | None = None, workers: int = 1) -> Any:
    """Roll out this rank's share of the episodes into ``OUT/recovery.rankK.json`` (kept when current)."""
    from dataclasses import asdict
    from pathlib import Path

    from ..fileio import atomic_write_json, read_json
    from .dagger import _rotations

    key = recovery_key(cfg, episodes, world_size)
    path = Path(out) / RECOVERY_FILE.format(rank=rank)
    if path.is_file() and read_json(path).get("key") == key:
        return path
    new_eps, new_samples = recovery_samples(cfg, episodes, progress, rank=rank, world_size=world_size,
                                            workers=workers)
    doc = {"key": key, "samples": [asdict(s) for s in new_samples],
           "rollouts": [{"source_episode": e.episode_id.rsplit("@", 1)[0],
                         "k": int(e.episode_id.rsplit(SOURCE, 1)[1]),
                         "record": {"actions": e.gt_actions,
                                    "positions": [list(map(float, p)) for p in e.gt_locations],
                                    "rotations": _rotations(e)}} for e in new_eps]}
    atomic_write_json(path, doc, indent=None)
    return path


def read_recovery(cfg: Any, episodes: list[Any], out: Any, world_size: int) -> tuple[list[Any], list[TrainSample]]:
    """Every rank's recovery roll-outs, in rank order, as pseudo-episodes and samples."""
    from pathlib import Path

    from ..errors import DataError
    from ..fileio import read_json
    from .dagger import _sample_from_json, pseudo_episode

    key = recovery_key(cfg, episodes, world_size)
    by_id = {str(e.episode_id): e for e in episodes}
    eps: list[Any] = []
    samples: list[TrainSample] = []
    for r in range(world_size):
        path = Path(out) / RECOVERY_FILE.format(rank=r)
        doc = read_json(path) if path.is_file() else None
        if doc is None or doc.get("key") != key:
            raise DataError(f"recovery roll-outs {path} are missing or from other settings", where=str(path),
                            fix="delete it; training rolls the recovery data out again")
        eps += [pseudo_episode(by_id[x["source_episode"]], x["record"], x["k"], tag=SOURCE) for x in doc["rollouts"]]
        samples += [_sample_from_json(x) for x in doc["samples"]]
    return eps, samples


def load_or_build_recovery(cfg: Any, episodes: list[Any], out: Any, dist: Any,
                           progress: Callable[[int, int, str], None] | None = None, workers: int = 1
                           ) -> tuple[list[Any], list[TrainSample]]:
    """The recovery roll-outs of this run: each rank rolls out its share into
    ``OUT/recovery.rankK.json`` (reused on resume when written with the same settings), then every
    rank reads all shards."""
    from .distributed import barrier

    write_recovery_shard(cfg, episodes, out, dist.rank, dist.world_size, progress if dist.is_main else None,
                         workers=workers)
    barrier(dist)
    return read_recovery(cfg, episodes, out, dist.world_size)
