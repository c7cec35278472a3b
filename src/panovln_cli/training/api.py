"""``run_training``: config → episodes → samples → cached frames → policy → trainer (→ DAgger).

This is what ``panovln train`` calls, in one process or in every torchrun worker.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..fileio import atomic_write_json
from .distributed import DistInfo, barrier, init_distributed, shutdown
from .loss import action_sequence_loss, scored_columns

log = logging.getLogger(__name__)
Progress = Callable[[int, int, str], None]


def default_out(cfg: Any) -> Path:
    return Path("runs") / f"train-{cfg.name.replace('/', '-')}-{time.strftime('%Y%m%d-%H%M%S')}"


DAGGER_INIT_MUST_MATCH = ("backbone", "horizon", "observation", "history_max_frames", "history_window",
                          "history_sampling", "current_erp_size", "history_erp_size", "geometry.encoder")


def check_dagger_init(cfg: Any) -> None:
    """Before any work: ``train.dagger_init`` needs DAgger rounds and a checkpoint trained with the
    settings the training samples are built with (horizon, history, observation sizes, geometry)."""
    from ..errors import ConfigError
    from ..policy.model import checkpoint_policy_config

    t = cfg.train
    check_dagger_rollout(cfg)
    if not t.dagger_init:
        return
    if t.dagger_rounds <= 0:
        raise ConfigError("train.dagger_init is set but there are no DAgger rounds", where="train.dagger_init",
                          fix="add --dagger ROUNDS (or set train.dagger_rounds)")
    mine, theirs = cfg.policy, checkpoint_policy_config(str(t.dagger_init))
    bad = [k for k in DAGGER_INIT_MUST_MATCH if _get(mine, k) != _get(theirs, k)]
    if bad:
        diff = ", ".join(f"policy.{k}: {_get(mine, k)!r} here, {_get(theirs, k)!r} in the checkpoint" for k in bad)
        raise ConfigError(f"train.dagger_init {t.dagger_init} was trained with other settings ({diff})",
                          where="train.dagger_init", fix="train with the checkpoint's preset, or set these keys to its values")


def check_dagger_rollout(cfg: Any) -> None:
    """``train.dagger_rollout_policy`` needs DAgger rounds and a checkpoint; its verifier needs it."""
    from ..errors import ConfigError
    from ..policy.model import checkpoint_policy_config

    t = cfg.train
    if t.dagger_rollout_verifier and not t.dagger_rollout_policy:
        raise ConfigError("train.dagger_rollout_verifier is set but there is no train.dagger_rollout_policy",
                          where="train.dagger_rollout_verifier",
                          fix="set train.dagger_rollout_policy=CKPT (the navigator it verifies), or unset it")
    if not t.dagger_rollout_policy:
        return
    if t.dagger_rounds <= 0:
        raise ConfigError("train.dagger_rollout_policy is set but there are no DAgger rounds",
                          where="train.dagger_rollout_policy", fix="add --dagger ROUNDS (or set train.dagger_rounds)")
    checkpoint_policy_config(str(t.dagger_rollout_policy))  # a clear DataError for a wrong directory
    if t.dagger_rollout_verifier:
        checkpoint_policy_config(str(t.dagger_rollout_verifier))


def dagger_init_policy(cfg: Any) -> tuple[Any, Any]:
    """The policy of ``train.dagger_init`` (its own network settings; :func:`check_dagger_init` first)."""
    from ..policy.model import PanoVLNPolicy

    check_dagger_init(cfg)
    policy = PanoVLNPolicy.from_pretrained(str(cfg.train.dagger_init), runtime=cfg.policy)
    return policy, policy.network


def _get(cfg: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        cfg = getattr(cfg, part)
    return cfg


def build_policy(cfg: Any) -> tuple[Any, Any]:
    """(policy object with ``save_pretrained``, its trainable ``nn.Module`` network)."""
    from ..policy.model import PanoVLNPolicy

    policy = PanoVLNPolicy.from_config(cfg)
    net = getattr(policy, "network", None) or getattr(policy, "model", None)
    if net is None:
        raise RuntimeError("PanoVLNPolicy exposes no network (.network/.model)")
    return policy, net


def load_policy_weights(cfg: Any) -> Callable[[Any, Path], None]:
    """A loader for ``--resume``: the policy's own ``from_pretrained``, copied into the live network."""

    def load(net: Any, directory: Path) -> None:
        from ..errors import DataError
        from ..policy.model import PanoVLNPolicy

        other = PanoVLNPolicy.from_pretrained(str(directory), runtime=cfg.policy).network
        fix = ("resume with the -c/--set policy settings the run was started with (OUT/config.resolved.yaml), "
               "or train into a new --out")
        try:
            missing, unexpected = net.load_state_dict(other.state_dict(), strict=False)
        except RuntimeError as e:  # tensor shapes differ (torch raises even with strict=False)
            raise DataError(f"the checkpoint does not match the network this config builds: "
                            f"{str(e).splitlines()[-1].strip()}", where=str(directory), fix=fix) from e
        if missing or unexpected:
            raise DataError(f"the checkpoint does not match the network this config builds: missing "
                            f"{missing[:3]}, unexpected {unexpected[:3]}", where=str(directory), fix=fix)

    return load


def policy_loss(model: Any, batch: dict[str, Any], position_weights=None,
                progress_weight: float = 0.0, goal_room_weight: float = 0.0) -> tuple[Any, dict[str, float]]:
    """Eq. 1 on the network's teacher-forcing logits; stats: per-position, first-action and
    full-sequence accuracy (the first action is the one that must come from the inputs).

    ``progress_weight`` > 0 adds the auxiliary route-progress loss of a network with a progress head
    (``policy.progress_head``): MSE between sigmoid(head) and the items' ``progress``;
    ``goal_room_weight`` > 0 the goal-room loss of a network with a goal-room head
    (``policy.goal_room_head``): BCE against the items' ``goal_room`` (``training.goal_room``)."""
    keep = scored_columns(batch["labels"])
    out = model(causal_only(batch), logits_to_keep=keep)
    logits = out.logits if hasattr(out, "logits") else out
    labels = batch["labels"][:, keep + 1].to(logits.device)
    pos = batch["action_positions"][:, keep + 1].to(logits.device)
    res = action_sequence_loss(logits, labels, pos, horizon=batch.get("horizon"), position_weights=position_weights,
                               aligned=True)
    m = res.position_mask
    acc = (res.correct.sum() / m.sum().clamp(min=1)).detach()
    seq = (((res.correct | ~m).all(dim=1)).float().mean()).detach()
    first = (res.correct[:, 0].float().sum() / m[:, 0].sum().clamp(min=1)).detach()
    stats = {"action_acc": float(acc), "first_acc": float(first), "sequence_acc": float(seq)}
    loss = res.loss
    if progress_weight > 0:
        pred = getattr(out, "progress_pred", None)
        if pred is None:
            raise RuntimeError("train.progress_weight > 0 needs a network with a progress head "
                               "(policy.progress_head=true) and batches with 'progress'")
        aux = progress_loss(pred, batch["progress"].to(pred.device))
        loss = loss + progress_weight * aux
        stats["progress_mse"] = float(aux.detach())
    if goal_room_weight > 0:
        from .goal_room import goal_room_loss

        logit = getattr(out, "goal_room_logit", None)
        if logit is None or "goal_room" not in batch:
            raise RuntimeError("train.goal_room_weight > 0 needs a network with a goal-room head "
                               "(policy.goal_room_head=true) and batches with 'goal_room'")
        target = batch["goal_room"].to(logit.device)
        aux = goal_room_loss(logit, target)
        loss = loss + goal_room_weight * aux
        keep = ~target.isnan()
        stats["goal_room_bce"] = float(aux.detach())
        stats["goal_room_acc"] = float(((logit[keep] > 0).float() == target[keep]).float().mean()) if bool(keep.any()) else float("nan")
    return loss, stats


def causal_only(batch: dict[str, Any]) -> dict[str, Any]:
    """The batch without its attention mask when the padding is all on the right (the collator's):
    causal attention alone then keeps every real token from seeing a pad, so the loss and gradients are
    the same, and SDPA runs its causal kernel (no mask tensor, the upper triangle skipped: ~10% of a
    tiny training step). Left-padded or holed masks are kept."""
    m = batch.get("attention_mask")
    if m is None or not bool((m[:, 1:] <= m[:, :-1]).all()) or not bool(m[:, 0].all()):
        return batch
    return {**batch, "attention_mask": None}


def optimizer_step(net: Any, opt: Any, loss: Any, max_grad_norm: float) -> float:
    """Backward, clip, step, zero: one plain update outside the Trainer (benchmarks, LR range test)."""
    import torch

    loss.backward()
    torch.nn.utils.clip_grad_norm_(net.parameters(), max_grad_norm)
    opt.step()
    opt.zero_grad(set_to_none=True)
    return float(loss.detach())


def progress_loss(pred: Any, target: Any) -> Any:
    """Mean squared error between sigmoid(pred) and the progress labels in [0, 1], NaN labels left out
    (0 with the graph kept when none is labelled, as DDP needs every rank to backprop)."""
    import torch

    keep = ~torch.isnan(target)
    if not bool(keep.any()):
        return pred.sum() * 0.0
    return ((torch.sigmoid(pred[keep].float()) - target[keep].float()) ** 2).mean()


def make_policy_loss(cfg: Any) -> Callable[[Any, dict[str, Any]], tuple[Any, dict[str, float]]]:
    """``policy_loss`` with the position weights of ``train.position_decay`` (1.0: Eq. 1 as in the paper)."""
    from .loss import decay_weights

    gamma = float(cfg.train.position_decay)
    pw = float(cfg.train.progress_weight)
    gw = float(cfg.train.goal_room_weight)
    check_aux_heads(cfg)
    if gamma == 1.0 and pw == 0 and gw == 0:
        return policy_loss
    weights = None if gamma == 1.0 else decay_weights(int(cfg.policy.horizon), gamma)
    return lambda model, batch: policy_loss(model, batch, position_weights=weights, progress_weight=pw,
                                            goal_room_weight=gw)


def check_aux_heads(cfg: Any) -> None:
    """An auxiliary loss weight needs its head (before any work)."""
    from ..errors import ConfigError

    if cfg.train.progress_weight > 0 and not cfg.policy.progress_head:
        raise ConfigError("train.progress_weight > 0 but the network has no progress head",
                          where="train.progress_weight", fix="add --set policy.progress_head=true (or set the weight to 0)")
    if cfg.train.goal_room_weight > 0 and not cfg.policy.goal_room_head:
        raise ConfigError("train.goal_room_weight > 0 but the network has no goal-room head",
                          where="train.goal_room_weight",
                          fix="add --set policy.goal_room_head=true (or set the weight to 0)")


def prepare_data(cfg: Any, out: Path, dist: DistInfo, progress: Progress | None = None,
                 episodes: list[Any] | None = None, samples: list[Any] | None = None):
    """Episodes, samples and a filled frame cache (rank 0 builds the synthetic benchmark first)."""
    from .dataset import TrainDataset
    from .frames import FrameCache
    from .samples import all_frame_keys, build_samples, erp_render_height, load_training_episodes

    if episodes is None:
        if dist.is_main:
            episodes = load_training_episodes(cfg, progress)
        barrier(dist)
        if not dist.is_main:
            episodes = load_training_episodes(cfg)
    from .prep_pool import default_prep_workers

    workers = default_prep_workers(cfg.train.prep_workers, dist.world_size)
    if samples is None:
        samples = build_samples(episodes, cfg)
        if cfg.train.recovery_rollouts > 0:
            from .recovery import load_or_build_recovery

            rec_eps, rec_samples = load_or_build_recovery(cfg, episodes, out, dist, progress, workers=workers)
            episodes, samples = list(episodes) + rec_eps, list(samples) + rec_samples
    if cfg.train.stop_radius_m is not None:
        from .stop_region import relabel_stop_region

        samples, counts = relabel_stop_region(episodes, samples, cfg.sim, float(cfg.train.stop_radius_m))
        log.info("stop-region labels (train.stop_radius_m=%g): %d of %d targets cut, %d now start with stop",
                 cfg.train.stop_radius_m, counts["changed"], counts["samples"], counts["first_action_stop"])
    cache_dir = Path(cfg.train.frame_cache_dir) if cfg.train.frame_cache_dir else out / "frames"
    cache = FrameCache(cache_dir, cfg.sim, perspective_hfov_deg=cfg.policy.perspective_hfov_deg,
                       erp_height=erp_render_height(cfg))
    by_key = {(e.scene_id, str(e.episode_id)): e for e in episodes}
    n = cache.ensure(all_frame_keys(samples, cfg), by_key, rank=dist.rank, world_size=dist.world_size,
                     workers=workers, progress=progress if dist.is_main else None)
    log.info("rendered %d new frames into %s", n, cache_dir)
    barrier(dist)
    lengths = {k: len(e.gt_actions) for k, e in by_key.items() if e.gt_actions}
    goal_room = None
    if cfg.train.goal_room_weight > 0:
        from .goal_room import goal_room_labels

        goal_room = goal_room_labels(episodes, samples, cfg.sim)
        pos = sum(goal_room.values())
        log.info("goal-room labels: %d of %d states inside the goal room", int(pos), len(goal_room))
    return episodes, samples, TrainDataset(samples, cache, cfg, lengths if cfg.policy.progress_head else None,
                                           route_lengths=lengths, goal_room=goal_room)


def sample_summary(samples: list[Any], cfg: Any) -> dict[str, Any]:
    from collections import Counter

    from .prior import input_free_prior

    first = Counter(s.target[0] for s in samples)
    prior = input_free_prior([s.target_words for s in samples])
    return {"samples": len(samples), "episodes": len({(s.scene_id, s.episode_id) for s in samples}),
            "sampling": cfg.data.sampling, "stride": cfg.data.stride, "horizon": cfg.policy.horizon,
            "observation": cfg.policy.observation,
            "first_action_counts": {k: first.get(i, 0) for i, k in enumerate(("stop", "forward", "left", "right"))},
            "sources": dict(Counter(s.source for s in samples)),
            "input_free_prior": {k: (round(v, 4) if isinstance(v, float) else v) for k, v in prior.items()}}


def train_once(cfg: Any, out: Path, dist: DistInfo, dataset: Any, *, policy: Any, net: Any, resume: bool,
               progress: Progress | None = None, train_cfg: Any = None, curriculum: bool = False):
    """One training phase; ``curriculum``: apply ``train.curriculum_steps`` (the first phase, not DAgger's)."""
    from .collator import Collator
    from .trainer import Trainer

    uses_geo = bool(getattr(net, "uses_geometry", False))
    tcfg = train_cfg or cfg.train
    if tcfg.mirror_augment:  # every state and its mirror image (training/mirror_augment.py)
        from .mirror_augment import MirrorAugmented

        dataset = MirrorAugmented(dataset)
    collate = Collator(policy.backbone if hasattr(policy, "backbone") else net.backbone, cfg.policy, geometry=uses_geo)
    trainer = Trainer(model=net, dataset=dataset, collate=collate, loss_fn=make_policy_loss(cfg),
                      train_cfg=tcfg, out=out, dist=dist, device=dist.device,
                      progress=progress, save_model=policy, load_model=load_policy_weights(cfg),
                      curriculum=make_curriculum(cfg, dataset) if curriculum else None)
    return trainer.run(resume=resume)


def make_curriculum(cfg: Any, dataset: Any):
    """The route-length curriculum of ``train.curriculum_steps`` over ``dataset`` (None when off)."""
    t = cfg.train
    if t.curriculum_steps <= 0:
        return None
    from ..errors import ConfigError
    from .curriculum import Curriculum, route_difficulty

    lengths = getattr(dataset, "route_lengths", None)
    if not lengths:
        raise ConfigError("train.curriculum_steps > 0 but the training data has no trajectory lengths",
                          where="train.curriculum_steps", fix="set it to 0 for this data source")
    try:
        difficulty = route_difficulty(dataset.samples, lengths)
    except ValueError as exc:
        raise ConfigError(f"train.curriculum_steps > 0 but {exc}", where="train.curriculum_steps",
                          fix="set it to 0, or train on episodes with reference actions") from exc
    return Curriculum(difficulty, t.curriculum_steps, t.curriculum_start, t.seed)


def run_training(loaded: Any, out: str | Path, *, resume: bool = False, progress: Progress | None = None,
                 command: list[str] | None = None, announce: Callable[[str], None] | None = None):
    """Train per ``loaded.config``; returns the last phase's :class:`~.trainer.TrainResult`."""
    from ..rundir import prepare_run_dir
    from .trainer import plan_batches, seed_everything

    cfg = loaded.config
    out = Path(out)
    check_dagger_init(cfg)
    from .stop_region import check_stop_radius

    check_stop_radius(cfg)
    from .mirror_augment import check_mirror_augment

    check_mirror_augment(cfg)
    dist = init_distributed(cfg.policy.device)
    try:
        if dist.is_main:
            prepare_run_dir(out, loaded, command=command)
        seed_everything(cfg.train.seed)
        episodes, samples, dataset = prepare_data(cfg, out, dist, progress)
        summary = sample_summary(samples, cfg)
        plan = plan_batches(cfg.train, dist.world_size)
        if dist.is_main:
            atomic_write_json(out / "samples.json", summary)
            if announce:
                announce(f"{summary['samples']} training states from {summary['episodes']} episodes "
                         f"({cfg.data.sampling} sampling, H={cfg.policy.horizon}, {cfg.policy.observation}); "
                         f"{plan.message}")
                prior = summary["input_free_prior"]
                announce(f"loss floor of a policy that ignores its inputs (action prior, {prior['context']} words "
                         f"of context): {prior['nll']:.3f}; a training loss that stays there means the policy "
                         "does not use what it sees or reads")
        seed_everything(cfg.train.seed)
        if cfg.train.dagger_init:
            policy, net = dagger_init_policy(cfg)
            result = None
            if announce and dist.is_main:
                announce(f"no expert phase: the DAgger rounds start from {cfg.train.dagger_init}")
        else:
            policy, net = build_policy(cfg)
            result = train_once(cfg, out, dist, dataset, policy=policy, net=net, resume=resume, progress=progress,
                                curriculum=True)
        if cfg.train.dagger_rounds > 0:
            from .dagger import run_dagger

            result = run_dagger(cfg, out, dist, episodes=episodes, samples=samples, policy=policy, net=net,
                                resume=resume, progress=progress, announce=announce)
        return result
    finally:
        shutdown(dist)
