"""``panovln build-data``: build data sets. One function per mode (see ``MODES``):

* ``synthetic-bench`` — the synthetic benchmark (procedural houses + R2R-style VLN-CE episodes,
  ``bench/synthetic.py``): ``panovln build-data --synthetic-bench [--out DIR]`` or
  ``panovln build-data -c smoke/synthetic-bench`` (the preset sets ``bench.build_synthetic``);
* ``routes`` — decision-centric training data (routes, instructions, sample selection; §3.3):
  ``panovln build-data --scenes N --workers K --out DIR`` (``datagen/dataset.py``), or the rewrite
  of an existing episode file's instructions with ``--rewrite FILE``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from .common import config_options, load


def run_synthetic_bench(loaded: Any, out: str | None) -> None:
    from rich.markup import escape

    from ..bench import synthetic_status
    from ..bench.synthetic import build_synthetic_benchmark
    from ..console import console, plain, progress, stdout, table

    cfg = loaded.config
    dest = Path(out) if out else Path(cfg.bench.synthetic_dir)
    status = synthetic_status(cfg, dest)
    n_houses = cfg.bench.houses_train + cfg.bench.houses_val_unseen
    console.print(f"[bold]synthetic benchmark[/] -> {escape(str(dest))}  (seed {cfg.bench.seed}, "
                  f"config {status.config_hash}, {n_houses} houses)")
    if status.replacing_note():
        plain(status.replacing_note())
    with progress("houses", total=n_houses) as update:
        state = {"done": 0}

        def cb(done: int, total: int, info: str) -> None:
            update(advance=done - state["done"], info=info, total=total)
            state["done"] = done

        man = build_synthetic_benchmark(cfg, dest, progress=cb)
    rows = [[split, c["houses"], c["episodes"], c["mean_geodesic_m"], c["mean_gt_actions"]]
            for split, c in man["splits"].items()]
    stdout.print(table("synthetic benchmark", ["split", "houses", "episodes", "mean geodesic (m)",
                                               "mean gt actions"], rows))
    b = man["build"]
    plain(f"written to {dest}: scenes/{man['scene_prefix']}/, episodes/<split>/<split>.json.gz, "
          f"manifest.json", err=False)
    if out:
        plain(f"evaluate on it: panovln eval --set bench.synthetic_dir={dest} (with this command's -c/--set "
              "bench.* settings: other bench settings rebuild it)", err=False)
    stdout.print(f"{b['houses_built']} houses built, {b['houses_reused']} reused, "
                 f"{man['rejected_pairs']} infeasible start/goal pairs discarded, {b['seconds']:.1f} s "
                 f"({b['workers']} worker{'s' if b['workers'] != 1 else ''})")


def _note_replaced_dataset(dest: Path, cfg: Any) -> None:
    """Say so before data of another configuration in ``dest`` is rebuilt (scene by scene)."""
    from ..console import plain
    from ..datagen.dataset import data_config_hash, replaced_config_hash

    old = replaced_config_hash(dest, cfg)
    if old:
        plain(f"note: {dest} holds data built with another configuration ({old}, now {data_config_hash(cfg)}): "
              "its scenes are rebuilt and replace it; use a new --out to keep both")


def run_routes(loaded: Any, out: str | None) -> None:
    from rich.markup import escape

    from ..console import console, progress, stdout, table

    cfg = loaded.config
    d = cfg.data
    dest = Path(out) if out else Path("data/routes")
    if d.rewrite:
        from ..datagen.rewrite import rewrite_episodes

        target = dest / "episodes" / "train" / "train.json.gz"
        console.print(f"[bold]rewrite[/] instructions of {escape(str(d.rewrite))} -> {escape(str(target))}")
        with progress("episodes", total=None) as update:
            state = {"done": 0}

            def cb(done: int, total: int, info: str) -> None:
                update(advance=done - state["done"], info=info, total=total)
                state["done"] = done

            res = rewrite_episodes(cfg, d.rewrite, d.scenes_dir or cfg.sim.scenes_dir, target, progress=cb)
        stdout.print(table("rewrite", ["episodes", "kept", "rejected"],
                           [[res["episodes"], res["kept"], res["rejected"]]]))
        return
    from ..datagen.dataset import build_dataset
    from ..rundir import prepare_run_dir

    _note_replaced_dataset(dest, cfg)
    prepare_run_dir(dest, loaded)
    src = d.scenes_dir or "procedural houses"
    console.print(f"[bold]decision-centric data[/] -> {escape(str(dest))}  ({d.scenes} scenes from {src}, "
                  f"{d.routes_per_scene} routes each, {d.workers} worker(s), generator {d.generator})")
    with progress("scenes", total=d.scenes) as update:
        state = {"done": 0}

        def cb(done: int, total: int, info: str) -> None:
            update(advance=done - state["done"], info=info, total=total)
            state["done"] = done

        rep = build_dataset(cfg, dest, progress=cb)
    rej = ", ".join(f"{k} {v}" for k, v in sorted(rep["rejected"].items())) or "none"
    rows = [["scenes", rep["scenes"]], ["candidate routes", rep["candidates"]], ["kept routes", rep["kept"]],
            ["rejected", rej], ["training states", rep["samples"]],
            ["branching points / route", rep["branching_points_per_route"]],
            ["branching / 10 m (kept)", rep["branching_per_10m"]],
            ["branching / 10 m (random routes)", rep["baseline_branching_per_10m"]],
            ["ratio vs random", rep["branching_ratio_vs_random"]],
            ["turns ≥ 30° / share 45–180°", f"{rep['turns']['turns_ge_30']} / {100 * rep['turns']['share_45_180']:.1f}%"]]
    if rep.get("area_agreement"):
        a = rep["area_agreement"]
        rows.append(["areas vs rooms (purity/coverage/ARI)", f"{a['purity']:.3f} / {a['coverage']:.3f} / {a['ari']:.3f}"])
    stdout.print(table("build-data", ["", "value"], rows))
    stdout.print(f"written to {dest}: episodes/train/train.json.gz (+_gt), samples/train.jsonl, stats.json, "
                 f"turn_angles.png ({rep['build_seconds']:.1f} s)", markup=False, highlight=False)
    stdout.print(f"train on it: panovln train --set 'train.data=[{dest}/episodes/train]' "
                 f"--set sim.scenes_dir={dest}/scenes", markup=False, highlight=False)


MODES: dict[str, Callable[[Any, str | None], None]] = {
    "synthetic-bench": run_synthetic_bench,
    "routes": run_routes,
}


@click.command("build-data")
@config_options()
@click.option("--synthetic-bench", "synthetic_bench", is_flag=True,
              help="build the synthetic benchmark (houses + VLN-CE episodes); same as --mode synthetic-bench")
@click.option("--mode", type=click.Choice(sorted(MODES)), default=None,
              help="what to build (default: synthetic-bench when the config sets bench.build_synthetic, "
                   "else routes)")
@click.option("--scenes", type=int, default=None, help="number of scenes (procedural houses unless --scenes-dir)")
@click.option("--workers", type=int, default=None, help="parallel worker processes over scenes")
@click.option("--scenes-dir", type=click.Path(file_okay=False), default=None,
              help="real HM3D/MP3D meshes instead of procedural houses")
@click.option("--generator", type=click.Choice(["template", "vlm"]), default=None,
              help="instruction generator (vlm: OpenAI-compatible endpoint from data.vlm)")
@click.option("--rewrite", type=click.Path(dir_okay=False), default=None,
              help="regenerate + verify the instructions of this VLN-CE episode file (ScaleVLN-rewrite)")
def build_data(config: str | None, overrides: tuple[str, ...], out: str | None, synthetic_bench: bool,
               mode: str | None, scenes: int | None, workers: int | None, scenes_dir: str | None,
               generator: str | None, rewrite: str | None) -> None:
    """Build decision-centric training data, or the synthetic benchmark (--synthetic-bench).

    \b
    Examples:
      panovln build-data --scenes 20 --workers 2 --out data/routes
      panovln build-data --scenes-dir data/scene_datasets/hm3d/train --scenes 800 --workers 16
      panovln build-data --rewrite scalevln/train.json.gz --scenes-dir data/scene_datasets --out data/rewrite
      panovln build-data --synthetic-bench --out data/synthetic
      panovln build-data -c smoke/synthetic-bench --out /tmp/bench
    """
    if synthetic_bench and mode not in (None, "synthetic-bench"):
        raise click.UsageError(f"--synthetic-bench contradicts --mode {mode}")
    extra = ["bench.build_synthetic=true"] if (synthetic_bench or mode == "synthetic-bench") else []
    for key, val in (("data.scenes", scenes), ("data.workers", workers), ("data.scenes_dir", scenes_dir),
                     ("data.generator", generator), ("data.rewrite", rewrite)):
        if val is not None:
            extra.append(f"{key}={val}")
    loaded = load(config, overrides, extra=extra)
    if mode is None:
        mode = "synthetic-bench" if loaded.config.bench.build_synthetic else "routes"
    MODES[mode](loaded, out)
