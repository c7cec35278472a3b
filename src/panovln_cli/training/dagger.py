"""DAgger (``panovln train --dagger ROUNDS``): roll out, relabel with the expert, aggregate, retrain.

Round ``r`` (β = ``train.dagger_beta[r-1]``, the last value repeating):

1. Roll out on the training episodes with the evaluation runner (``evaluation/runner.py``) and the
   configured execution strategy; the acting policy is a :class:`MixedPolicy`: at each policy call,
   with probability β the expert's next H actions (shortest-path follower from the current state),
   otherwise the learned policy's plan. Mixing is per call, seeded by (seed, round, episode, call).
2. Select states of each visited trajectory with the data sampling rule (``sampling.py``) and label
   each with the expert's next H actions *from that state* toward the goal
   (``sim/follower.shortest_path_actions``), padded with stop.
3. Render the visited states into the frame cache, aggregate with all earlier samples and continue
   training the current weights for ``train.epochs`` on the aggregate (``OUT/dagger-rR``).

Ranks shard the episodes; each writes ``OUT/dagger-rR/rollouts.rankK.json``. A finished round
(``OUT/dagger-rR/final``) is skipped on ``--resume``.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from ..actions import ACTIONS, STOP, pad_with_stop
from ..fileio import atomic_write_json, read_json
from ..policy.base import Plan, PolicyInput, one_hot_plan
from ..sampling import select_states_from_config, stable_seed
from .distributed import DistInfo, barrier
from .frames import trajectory_fingerprint
from .samples import SCENES_DIR_KEY, TrainSample, erp_render_height, history_indices

log = logging.getLogger(__name__)
HEADINGS_KEY = "_headings"  # Episode.extra: recorded headings of a visited trajectory


def beta_for_round(betas: list[float], r: int) -> float:
    """β of round ``r`` (1-based); the last listed value repeats."""
    if not betas:
        return 0.0
    return float(betas[min(r - 1, len(betas) - 1)])


def expert_actions(sim: Any, state: Any, goal: Any, horizon: int) -> list[int]:
    """The expert's next ``horizon`` actions from ``state`` (shortest path, stop-padded)."""
    from ..sim.follower import shortest_path_actions

    # the follower's first H actions only depend on its first H steps: roll out H, not to the goal
    # (at the step limit it appends a stop, which falls beyond the H kept)
    acts, _ = shortest_path_actions(sim, state, goal, max_steps=horizon + 1)
    return pad_with_stop([int(a) for a in acts], horizon)


class MixedPolicy:
    """β-mixture of the expert and the learned policy, decided once per policy call.

    Several episodes may be in flight (:meth:`plan_batch`, the batched runner): each keeps its own
    goal, scene and call index, and the learner plans the calls the expert does not take as one batch."""

    name = "dagger-mixture"

    def __init__(self, learner: Any, beta: float, horizon: int, seed: int, round_: int):
        self.learner = learner
        self.beta = float(beta)
        self.horizon = int(horizon)
        self.needs_observation = True
        self.seed = seed
        self.round = round_
        self.sim = None
        self._episodes: dict[str, dict[str, Any]] = {}  # episode id -> goal, scene, calls
        self.episode_id = ""  # the episode reset last
        self.total_calls = 0
        self.expert_calls = 0

    @property
    def needs_depth(self) -> bool:
        return bool(getattr(self.learner, "needs_depth", False))

    @property
    def calls(self) -> int:
        """Policy calls so far in the episode reset last (its call index seeds the mixing)."""
        ep = self._episodes.get(self.episode_id)
        return int(ep["calls"]) if ep else 0

    def reset(self, episode: Any = None, sim: Any = None) -> None:
        self.sim = sim
        self.episode_id = str(getattr(episode, "episode_id", ""))
        goal = np.asarray(episode.goal_position, dtype=np.float64) if episode is not None else None
        self._episodes[self.episode_id] = {"goal": goal, "scene": getattr(episode, "scene_id", None), "calls": 0}
        self.learner.reset(episode=episode, sim=sim)

    def _expert_due(self, inp: PolicyInput) -> bool:
        ep = self._episodes.setdefault(str(inp.episode_id), {"goal": None, "scene": None, "calls": 0})
        rng = np.random.default_rng(stable_seed(self.seed, (self.round, str(inp.episode_id), ep["calls"])))
        ep["calls"] += 1
        self.total_calls += 1
        due = bool(rng.random() < self.beta)
        self.expert_calls += int(due)
        return due

    def _expert_plan(self, inp: PolicyInput) -> Plan:
        ep = self._episodes[str(inp.episode_id)]
        sim, scene = self.sim, ep["scene"]
        if sim is None or scene is None or sim.scene_id == scene:
            return one_hot_plan(expert_actions(sim, inp.state, ep["goal"], self.horizon))
        # batched: the shared simulator is in another episode's scene; plan in this one, then put it back
        from ..sim.follower import _safe_state

        was, saved = sim.scene_id, _safe_state(sim)
        sim.load_scene(scene)
        try:
            return one_hot_plan(expert_actions(sim, inp.state, ep["goal"], self.horizon))
        finally:
            if was is not None:
                sim.load_scene(was)
                if saved is not None:
                    sim.set_state(saved)

    def plan(self, inp: PolicyInput) -> Plan:
        return self.plan_batch([inp])[0]

    def plan_batch(self, inputs: list[PolicyInput]) -> list[Plan]:
        due = [self._expert_due(i) for i in inputs]
        mine = [i for i, d in zip(inputs, due) if not d]
        if not mine:
            learned: list[Plan] = []
        elif len(mine) > 1 and callable(getattr(self.learner, "plan_batch", None)):
            learned = list(self.learner.plan_batch(mine))
        else:
            learned = [self.learner.plan(i) for i in mine]
        it = iter(learned)
        return [self._expert_plan(i) if d else next(it) for i, d in zip(inputs, due)]


def pseudo_episode(episode: Any, record: dict, round_: int, tag: str = "dagger") -> Any:
    """The visited trajectory as an episode (actions/locations/headings) for the frame cache."""
    from dataclasses import replace

    from ..erp import quat_to_heading

    eid = f"{episode.episode_id}@{tag}{round_}"
    extra = dict(episode.extra)
    extra[HEADINGS_KEY] = [float(quat_to_heading(r)) for r in record["rotations"]]
    return replace(episode, episode_id=eid, gt_actions=[int(a) for a in record["actions"]] or [STOP],
                   gt_locations=[np.asarray(p, dtype=np.float64) for p in record["positions"]], extra=extra)


def label_rollout(sim: Any, episode: Any, record: dict, cfg: Any, round_: int,
                  source: str = "dagger", extra_states: list[int] | None = None) -> tuple[Any, list[TrainSample]]:
    """Samples of one visited trajectory, labelled with the expert's next H actions (at the data
    sampling rule's states, plus ``extra_states``)."""
    from ..sim.base import AgentState

    ep = pseudo_episode(episode, record, round_, tag=source)
    acts = list(ep.gt_actions)
    n_states = len(record["positions"])
    chosen = set(select_states_from_config(acts, cfg.data, key=ep.episode_id)) | set(extra_states or ())
    states = sorted(t for t in chosen if 0 <= t < n_states)
    goal = np.asarray(episode.goal_position, dtype=np.float64)
    fp = trajectory_fingerprint(ep, cfg.sim, erp_render_height(cfg))
    out = []
    for t in states:
        st = AgentState(np.asarray(record["positions"][t], dtype=np.float64),
                        np.asarray(record["rotations"][t], dtype=np.float64))
        target = expert_actions(sim, st, goal, cfg.policy.horizon)
        out.append(TrainSample(episode_id=ep.episode_id, scene_id=ep.scene_id, instruction=ep.instruction_text,
                               step=int(t), target=tuple(target),
                               history=tuple(history_indices(t, cfg.policy.history_max_frames,
                                                             cfg.policy.history_window, cfg.policy.history_sampling)),
                               source=source, trajectory=fp))
    return ep, out


def rollout_round(cfg: Any, episodes: list[Any], policy: Any, round_: int, dist: DistInfo,
                  progress: Callable | None = None, workers: int = 1,
                  scratch: str | Path | None = None) -> tuple[list[Any], list[TrainSample], dict]:
    """Roll out this rank's share of ``episodes`` with the β-mixture and label the visited states.

    Up to ``eval.batch`` episodes advance together (the batched evaluation runner: one batched
    learner call for the calls the expert does not take); the roll-outs are those of one episode at a
    time, and the samples are labelled in episode order. ``workers`` > 1 (with a ``scratch`` folder for
    the current weights): chunks of episodes are rolled out by that many processes (:mod:`.prep_pool`),
    each loading the weights saved there; the results are put back in episode order."""
    beta = beta_for_round(list(cfg.train.dagger_beta), round_)
    mine = episodes[dist.rank::dist.world_size]
    stats = {"round": round_, "beta": beta, "episodes": 0, "success": 0, "steps": 0, "expert_calls": 0, "calls": 0}
    external = cfg.train.dagger_rollout_policy
    policy.network.eval()
    try:
        if workers > 1 and scratch is not None and len(mine) > 1:
            from . import prep_pool

            path = Path(external or Path(scratch) / "rollout-policy")
            if not external:
                policy.save_pretrained(str(path))
            chunks = prep_pool.chunked(mine, [1] * len(mine), max(int(cfg.eval.batch), len(mine) // (4 * workers)))
            parts: dict[int, tuple[list[Any], list[TrainSample], dict]] = {}

            def finished(i: int, part: tuple[list[Any], list[TrainSample], dict]) -> None:
                parts[i] = part
                if progress:
                    progress(sum(p[2]["episodes"] for p in parts.values()), len(mine),
                             f"dagger: round {round_} rollouts")

            try:
                prep_pool.run_chunks(_rollout_chunk, [(cfg, str(path), round_, c) for c in chunks], workers,
                                     cfg.sim, finished)
            finally:
                if not external:
                    import shutil

                    shutil.rmtree(path, ignore_errors=True)
            results = [parts[i] for i in range(len(chunks))]
        else:
            from ..sim.base import SimulatorPerScenesDir

            learner = load_rollout_policy(cfg, external) if external else policy
            with SimulatorPerScenesDir(cfg.sim) as sims:
                results = [_rollout_and_label(cfg, mine, learner, round_, sims, progress)]
    finally:
        policy.network.train()
    new_eps = [e for r in results for e in r[0]]
    new_samples = [s for r in results for s in r[1]]
    for r in results:
        for k in ("episodes", "success", "steps", "expert_calls", "calls"):
            stats[k] += r[2][k]
    return new_eps, new_samples, stats


def _rollout_and_label(cfg: Any, eps: list[Any], policy: Any, round_: int, sims: Any,
                       progress: Callable | None = None) -> tuple[list[Any], list[TrainSample], dict]:
    """Roll ``eps`` out with the β-mixture (batched runner, per scenes directory) and label them in order."""
    from ..cge import make_strategy
    from ..evaluation.batched import run_batched
    from ..evaluation.runner import EpisodeRunner

    mixed = MixedPolicy(policy, beta_for_round(list(cfg.train.dagger_beta), round_), cfg.policy.horizon,
                        cfg.train.seed, round_)
    records: dict[str, dict] = {}
    by_dir: dict[str, list[Any]] = {}
    for ep in eps:
        by_dir.setdefault(str(ep.extra.get(SCENES_DIR_KEY, cfg.sim.scenes_dir)), []).append(ep)

    def done(rec: dict) -> None:
        records[str(rec["episode_id"])] = rec
        if progress:
            progress(len(records), len(eps), f"dagger: round {round_} rollouts")

    labelled: dict[str, tuple[Any, list[TrainSample]]] = {}
    for d, group in by_dir.items():
        sim = sims.get(d)
        run_batched(EpisodeRunner(sim, mixed, make_strategy(cfg.cge), cfg), group, done, batch=int(cfg.eval.batch))
        for ep in group:  # each label in its own scene
            if sim.scene_id != ep.scene_id:
                sim.load_scene(ep.scene_id)
            rec = records[str(ep.episode_id)]
            labelled[str(ep.episode_id)] = label_rollout(sim, ep, rec, cfg, round_,
                                                         extra_states=stop_states(cfg, rec))
    stats = {"episodes": len(eps), "success": sum(int(bool(r.get("success"))) for r in records.values()),
             "steps": sum(len(r["actions"]) for r in records.values()),
             "expert_calls": mixed.expert_calls, "calls": mixed.total_calls}
    order = [str(ep.episode_id) for ep in eps]
    return [labelled[i][0] for i in order], [s for i in order for s in labelled[i][1]], stats


_WORKER_POLICIES: dict[str, Any] = {}  # a pool worker's learner, by checkpoint path


def _rollout_chunk(cfg: Any, path: str, round_: int, eps: list[Any]) -> tuple[list[Any], list[TrainSample], dict]:
    """One pool task of :func:`rollout_round`: the weights saved at ``path``, this worker's simulators."""
    from ..policy.model import PanoVLNPolicy
    from .prep_pool import worker_sims

    if path not in _WORKER_POLICIES:
        _WORKER_POLICIES.clear()
        if cfg.train.dagger_rollout_policy:
            _WORKER_POLICIES[path] = load_rollout_policy(cfg, path)
        else:
            _WORKER_POLICIES[path] = PanoVLNPolicy.from_pretrained(path, runtime=cfg.policy)
        _WORKER_POLICIES[path].network.eval()
    return _rollout_and_label(cfg, eps, _WORKER_POLICIES[path], round_, worker_sims())


def load_rollout_policy(cfg: Any, path: str) -> Any:
    """``train.dagger_rollout_policy`` (its own network settings, this run's run-time settings) with
    ``train.dagger_rollout_verifier`` as its stop verifier."""
    from ..policy.model import PanoVLNPolicy

    t = cfg.train
    runtime = cfg.policy.model_copy(update={"stop_verifier": t.dagger_rollout_verifier,
                                            "stop_verifier_threshold": t.dagger_rollout_verifier_threshold})
    policy = PanoVLNPolicy.from_pretrained(str(path), runtime=runtime)
    policy.network.eval()
    return policy


def stop_states(cfg: Any, record: dict) -> list[int]:
    """The state where a roll-out of ``train.dagger_rollout_policy`` called stop (where a stop verifier
    trained on it must decide); none for plain DAgger, whose states follow the sampling rule alone."""
    if not cfg.train.dagger_rollout_policy or not record.get("stop_called"):
        return []
    return [len(record["actions"]) - 1]  # the step whose action was the stop


def _sample_from_json(d: dict) -> TrainSample:
    return TrainSample(**{**d, "target": tuple(d["target"]), "history": tuple(d["history"])})


def run_dagger(cfg: Any, out: Path, dist: DistInfo, *, episodes: list[Any], samples: list[TrainSample],
               policy: Any, net: Any, resume: bool = False, progress: Callable | None = None,
               announce: Callable[[str], None] | None = None):
    from .api import load_policy_weights, prepare_data, train_once
    from .prep_pool import default_prep_workers
    from .samples import subset_episodes

    pool = [e for e in episodes if e.gt_actions and "@" not in str(e.episode_id)]  # not recovery roll-outs
    if cfg.train.dagger_episodes is not None and cfg.train.dagger_episodes < len(pool):
        # a seeded subset over all houses (file order groups episodes by house)
        pool = subset_episodes(pool, cfg.train.dagger_episodes, int(cfg.train.seed), "train.dagger_episodes")
    all_eps, all_samples = list(episodes), list(samples)
    workers = default_prep_workers(cfg.train.prep_workers, dist.world_size)
    result = None
    for r in range(1, cfg.train.dagger_rounds + 1):
        rdir = Path(out) / f"dagger-r{r}"
        rdir.mkdir(parents=True, exist_ok=True)
        roll = rdir / f"rollouts.rank{dist.rank}.json"
        if not (resume and roll.is_file()):
            new_eps, new_samples, stats = rollout_round(cfg, pool, policy, r, dist, progress, workers=workers,
                                                        scratch=rdir)
            atomic_write_json(roll, {"stats": stats, "samples": [asdict(s) for s in new_samples],
                                     "rollouts": [{"source_episode": e.episode_id.rsplit("@", 1)[0],
                                                   "record": {"actions": e.gt_actions,
                                                              "positions": [list(map(float, p)) for p in e.gt_locations],
                                                              "rotations": _rotations(e)}}
                                                  for e in new_eps]})
        barrier(dist)
        stats = read_json(rdir / "rollouts.rank0.json")["stats"]
        n_new = n_kept = 0
        for k in range(dist.world_size):  # every rank reads every rank's rollouts
            data = read_json(rdir / f"rollouts.rank{k}.json")
            eps_by_id = {str(e.episode_id): e for e in pool}
            all_eps += [pseudo_episode(eps_by_id[x["source_episode"]], x["record"], r) for x in data["rollouts"]]
            new = [_sample_from_json(s) for s in data["samples"]]
            if cfg.train.dagger_balance:
                new = balanced_subset(new, samples, seed=int(cfg.train.seed) * 1000 + r * 10 + k)
            n_new += len(data["samples"])
            n_kept += len(new)
            all_samples += new
        if announce and dist.is_main:
            announce(f"DAgger round {r}: beta {stats['beta']}, {stats['episodes']} rollouts, "
                     f"{stats['success']} successful; {len(all_samples)} samples in the aggregate"
                     + (f" (class-balanced: kept {n_kept} of its {n_new} new states)" if cfg.train.dagger_balance
                        else ""))
        # one frame cache for all phases (OUT/frames unless train.frame_cache_dir)
        _, _, dataset = prepare_data(cfg, Path(out), dist, progress, episodes=all_eps, samples=all_samples)
        if resume and (rdir / "final").is_dir():
            load_policy_weights(cfg)(net, rdir / "final")
            continue
        result = train_once(cfg, rdir, dist, dataset, policy=policy, net=net, resume=resume, progress=progress)
    return result


def balanced_subset(new: list[TrainSample], reference: list[TrainSample], seed: int) -> list[TrainSample]:
    """The largest seeded subset of ``new`` whose first-action class shares equal ``reference``'s.

    A round's roll-outs visit mostly states the learner got wrong, whose expert label is a turn; adding
    them all shifts the aggregate away from stopping and going forward (``train.dagger_balance``). Each
    class keeps ``round(K * share)`` states, K as large as the scarcest class allows; a class absent from
    ``reference`` keeps none. Order within the result follows ``new``."""
    import random
    from collections import Counter, defaultdict

    ref = Counter(s.target[0] for s in reference)
    total = sum(ref.values())
    if not new or not total:
        return []
    by_class: dict[int, list[int]] = defaultdict(list)
    for i, s in enumerate(new):
        by_class[s.target[0]].append(i)
    k_total = min(len(by_class.get(c, [])) / (n / total) for c, n in ref.items() if n)
    rng = random.Random(seed)
    keep: set[int] = set()
    for c, idx in sorted(by_class.items()):
        k = min(len(idx), round(k_total * ref.get(c, 0) / total))
        keep.update(rng.sample(idx, k))
    return [s for i, s in enumerate(new) if i in keep]


def _rotations(ep: Any) -> list[list[float]]:
    from ..erp import heading_to_quat

    return [list(map(float, heading_to_quat(h))) for h in ep.extra[HEADINGS_KEY]]


__all__ = ["MixedPolicy", "beta_for_round", "expert_actions", "label_rollout", "rollout_round", "run_dagger",
           "ACTIONS"]
