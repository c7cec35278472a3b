"""``load_episodes(cfg, split)``: the one way every command gets a configured benchmark's episodes.

``panovln eval`` (every rank), ``train`` (each ``synthetic:`` / ``r2r:`` / ``rxr:`` source of
``train.data``), ``serve-robot`` (``--episode``) and ``replay`` come through here, so a benchmark
is found, built and checked by the same rules everywhere.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from ..errors import DataError
from .format import Episode, read_episodes
from .paths import benchmark_paths, dataset_paths, filter_languages

Progress = Callable[[int, int, str], None]
SYNTHETIC_WAIT_S = 3600.0  # ranks > 0 wait this long for rank 0 to build the synthetic benchmark
WAIT_POLL_S = 2.0


def load_episodes(cfg: Any, split: str | None = None, *, progress: Progress | None = None,
                  build: bool = True) -> tuple[list[Episode], str]:
    """Episodes of ``split`` (default ``bench.split``) of the benchmark ``cfg.bench`` names, and the
    directory their ``scene_id`` s are relative to.

    * ``bench.dataset``: a ``panovln build-data`` directory (``ROOT/episodes/<split>/``);
    * ``bench.name`` ``r2r`` / ``rxr``: the VLN-CE files under ``bench.data_dir`` (RxR-CE filtered to
      ``bench.languages``); a missing file is a :class:`DataError` saying where to get it;
    * ``synthetic``: ``bench.synthetic_dir``, built first when needed under the one rebuild rule of
      :func:`~.synthetic.ensure_synthetic_benchmark` — built when missing or incomplete, rebuilt when
      an older generator wrote it, **refused** (a :class:`DataError`, nothing written) when it was built
      from other settings or is a build-data dataset. ``progress(done, total, info)`` follows a build.
      With ``build=False`` (ranks other than 0 of a distributed run) this waits for rank 0 to build it
      (the same refusals apply at once).

    Ground truth (``*_gt``) is attached when present; ``bench.episodes`` keeps the first N; a split with
    no episode is a :class:`DataError`.
    """
    b = cfg.bench
    split = split or b.split
    if b.dataset:
        paths = dataset_paths(b.dataset, split)
    else:
        if b.name == "synthetic":
            _prepare_synthetic(cfg, progress, build)
        paths = benchmark_paths(b, split)  # DataError with where to get it if missing
    episodes = read_episodes(paths.episodes, gt_path=paths.gt if paths.gt is not None else "auto")
    if b.name == "rxr" and not b.dataset:
        episodes = filter_languages(episodes, b.languages, where=str(paths.episodes))
    if b.episodes is not None:
        episodes = episodes[: b.episodes]
    if not episodes:
        raise DataError("the benchmark split has no episodes", where=str(paths.episodes))
    return list(episodes), str(paths.scenes_dir)


def _prepare_synthetic(cfg: Any, progress: Progress | None, build: bool) -> None:
    from .manifest import is_current, synthetic_status
    from .synthetic import ensure_synthetic_benchmark

    if build:
        ensure_synthetic_benchmark(cfg, progress=progress)
        return
    deadline = time.monotonic() + SYNTHETIC_WAIT_S
    while not is_current(cfg):
        err = synthetic_status(cfg).refusal()
        if err is not None:
            raise err
        if time.monotonic() > deadline:
            raise DataError("rank 0 did not finish building the synthetic benchmark in time",
                            where=cfg.bench.synthetic_dir,
                            fix="build it first: panovln build-data --synthetic-bench, then relaunch")
        time.sleep(WAIT_POLL_S)
