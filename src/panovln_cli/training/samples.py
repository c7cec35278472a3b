"""Training samples: trajectory → state t → (instruction, current frame, history frames, H targets).

A :class:`TrainSample` is small (ids and indices only); the images come from the frame cache
(``frames.py``). History frames follow the policy's history rule (``history_indices``: up to
``history_max_frames`` earlier frames from the latest ``history_window`` observations), so
training sees exactly the frames evaluation would feed the policy at that step.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from ..actions import ACTIONS
from ..errors import ConfigError, DataError
from ..sampling import expert_target, normalise_actions, select_states_from_config
from .frames import FrameKey, trajectory_fingerprint

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TrainSample:
    episode_id: str
    scene_id: str
    instruction: str
    step: int
    target: tuple[int, ...]  # H expert action ids, stop-padded
    history: tuple[int, ...]  # earlier state indices, oldest first
    source: str = "expert"  # "expert" | "dagger"
    trajectory: str = ""  # frames.trajectory_fingerprint of the episode

    @property
    def target_words(self) -> list[str]:
        return [ACTIONS[a] for a in self.target]


def history_indices(step: int, max_frames: int, window: int, mode: str = "grid") -> list[int]:
    """The policy's history rule (``policy.inputs.history_indices``, the single source of truth:
    training samples, DAgger and evaluation all sample history with it)."""
    from ..policy.inputs import history_indices as policy_rule

    return list(policy_rule(step, max_frames, window, mode))


def samples_for_episode(episode: Any, cfg: Any, *, states: Iterable[int] | None = None,
                        source: str = "expert") -> list[TrainSample]:
    acts = episode.gt_actions
    if not acts:
        return []
    acts = normalise_actions(acts)
    chosen = list(states) if states is not None else select_states_from_config(acts, cfg.data,
                                                                                key=episode.episode_id)
    h = cfg.policy.horizon
    fp = trajectory_fingerprint(episode, cfg.sim, erp_render_height(cfg))
    out = []
    for t in chosen:
        out.append(TrainSample(
            episode_id=str(episode.episode_id), scene_id=episode.scene_id, instruction=episode.instruction_text,
            step=int(t), target=tuple(expert_target(acts, t, h)),
            history=tuple(history_indices(t, cfg.policy.history_max_frames, cfg.policy.history_window,
                                          cfg.policy.history_sampling)),
            source=source, trajectory=fp))
    return out


def build_samples(episodes: list[Any], cfg: Any) -> list[TrainSample]:
    """All samples of ``episodes`` under ``data.sampling`` (decision or random)."""
    out: list[TrainSample] = []
    skipped = 0
    for ep in episodes:
        s = samples_for_episode(ep, cfg)
        skipped += not s
        out.extend(s)
    if skipped:
        log.warning("%d episodes without gt actions were skipped", skipped)
    if not out:
        raise DataError("no training samples: no episode has gt actions", where=", ".join(cfg.train.data),
                        fix="use episodes with a {split}_gt.json.gz (or build them with 'panovln build-data')")
    return out


def frame_sizes(cfg: Any) -> tuple[tuple[int, int], tuple[int, int]]:
    """(current size, history size) the policy consumes, as (W, H)."""
    if cfg.policy.observation == "perspective":
        return tuple(cfg.policy.perspective_current_size), tuple(cfg.policy.perspective_history_size)
    from ..policy.geometry_inputs import current_render_size

    # the current frame at the size the policy asks for (its geometry encoder's input, 1036x518,
    # when one is on): the encoder takes it as is, the VLM's 960x480 image is downsized from it
    cur = current_render_size(cfg.policy) or cfg.policy.current_erp_size
    return tuple(cur), tuple(cfg.policy.history_erp_size)


def erp_render_height(cfg: Any) -> int:
    """ERP height training frames are rendered at: what evaluation renders for this policy
    (``sim.erp_height``, raised to the geometry encoder's input height, ``policy.geometry_inputs.render_height``)."""
    from ..policy.geometry_inputs import current_render_size, render_height

    return render_height(cfg.sim.erp_height, current_render_size(cfg.policy))


def frame_keys(sample: TrainSample, cfg: Any) -> tuple[FrameKey, list[FrameKey]]:
    cur, hist = frame_sizes(cfg)
    mode = cfg.policy.observation
    return (FrameKey(sample.scene_id, sample.episode_id, sample.step, cur, mode, sample.trajectory),
            [FrameKey(sample.scene_id, sample.episode_id, i, hist, mode, sample.trajectory) for i in sample.history])


def depth_key(sample: TrainSample, cfg: Any) -> FrameKey | None:
    """The current range panorama of a sample, when the geometry encoder is ``depth`` and reads the
    simulator's range (else None)."""
    g = cfg.policy.geometry
    if g.encoder != "depth" or g.range_from_rgb or cfg.policy.observation == "perspective":
        return None  # (range_from_rgb: the range is predicted from the current RGB frame)
    return FrameKey(sample.scene_id, sample.episode_id, sample.step, tuple(g.input_size), "depth", sample.trajectory)


def all_frame_keys(samples: Iterable[TrainSample], cfg: Any) -> list[FrameKey]:
    keys: set[FrameKey] = set()
    for s in samples:
        c, h = frame_keys(s, cfg)
        keys.add(c)
        keys.update(h)
        d = depth_key(s, cfg)
        if d is not None:
            keys.add(d)
    return sorted(keys, key=lambda k: (k.scene_id, k.episode_id, k.step, k.size))


def split_source_limit(src: str) -> tuple[str, int | None]:
    """``'SOURCE@N'`` -> (``'SOURCE'``, N): use N episodes of that source (matched-count comparisons)."""
    base, sep, tail = src.rpartition("@")
    if sep and base and tail.isdigit():
        if int(tail) < 1:
            raise ConfigError(f"training data source {src!r} asks for {tail} episodes", where="train.data",
                              fix="write SOURCE@N with N >= 1, or drop the @N suffix")
        return base, int(tail)
    return src, None


def subset_episodes(eps: list[Any], n: int, seed: int, src: str) -> list[Any]:
    """N episodes drawn with ``seed``, in file order; a smaller N gives a subset of a larger one."""
    import numpy as np

    if n > len(eps):
        raise DataError(f"training data source {src!r} has only {len(eps)} episodes, {n} requested",
                        where="train.data", fix=f"use at most @{len(eps)}, or a larger episode file")
    keep = np.sort(np.random.default_rng(seed).permutation(len(eps))[:n])
    return [eps[i] for i in keep]


def parse_source(src: str) -> tuple[str, str]:
    kind, _, split = src.partition(":")
    if kind in ("synthetic", "r2r", "rxr") and split:
        return kind, split
    if not split:
        return "dir", src
    raise ConfigError(f"unknown training data source {src!r}", where="train.data",
                      fix="use 'synthetic:train', 'r2r:train', 'rxr:train' or a dataset directory")


SCENES_DIR_KEY = "_scenes_dir"  # Episode.extra key: where the episode's scenes live


def load_training_episodes(cfg: Any, progress: Callable | None = None) -> list[Any]:
    """Episodes of every ``train.data`` source, each tagged with its scenes directory.

    ``synthetic:SPLIT`` / ``r2r:SPLIT`` / ``rxr:SPLIT`` load that benchmark split with
    :func:`~panovln_cli.bench.load_episodes` (the one rule eval uses: the synthetic benchmark is
    built on first use and never rebuilt over one of other settings; ``bench.episodes`` and
    ``bench.dataset`` are eval's and do not apply); anything else is an episode file
    (``*.json.gz`` with its ``*_gt.json.gz``) or a directory holding one, whose scenes are in
    ``sim.scenes_dir``. A suffix ``@N`` on any source uses N of its episodes (drawn with
    ``train.seed``, nested across N).
    """
    from pathlib import Path

    from ..bench import load_episodes
    from ..bench.format import read_episodes

    out: list[Any] = []
    for spec in cfg.train.data:
        src, limit = split_source_limit(spec)
        kind, split = parse_source(src)
        if kind == "dir":
            path = Path(split)
            if path.is_dir():
                cands = sorted(path.glob("*.json.gz"))
                cands = [c for c in cands if not c.name.endswith("_gt.json.gz")]
                if len(cands) != 1:
                    raise DataError(f"expected one episode file in {path}, found {len(cands)}", where="train.data",
                                    fix="name the episode file itself (e.g. data/routes/train/train.json.gz)")
                path = cands[0]
            eps = read_episodes(path)
            scenes = cfg.sim.scenes_dir
        else:
            bench = cfg.bench.model_copy(update={"name": kind, "split": split, "episodes": None, "dataset": None})
            eps, scenes = load_episodes(cfg.model_copy(update={"bench": bench}), split, progress=progress)
        if limit is not None:
            eps = subset_episodes(list(eps), limit, int(cfg.train.seed), spec)
        for e in eps:
            e.extra[SCENES_DIR_KEY] = str(scenes)
        out.extend(eps)
    if cfg.train.max_episodes is not None:
        out = out[: cfg.train.max_episodes]
    return out
