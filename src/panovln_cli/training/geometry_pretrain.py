"""Pretraining the tiny PanoVGGT aggregator into a geometry encoder: synthetic RGB → range panoramas.

The policy's ``policy.geometry.tiny`` PanoVGGT (:class:`~panovln_cli.policy.panovggt.Aggregator`,
126×252 → 9×18 grid, 64-d) has random weights and so carries no geometry. This job gives it some,
then the policy freezes it as the paper freezes PanoVGGT (§3.4):

* data: RGB + range ERPs rendered by the simulator at random navigable positions and headings of the
  ``bench`` train houses (training) and of the ``val_dev`` houses of ``geometry_pretrain.val_bench``
  (measurement: houses never trained on); rendered at ``sim.erp_height`` and resized to
  ``policy.geometry.input_size`` as the policy does (RGB cv2 INTER_AREA, range via
  :func:`~panovln_cli.policy.geometry.depth_input`: clamped to ``DEPTH_MAX_M``, stored as float16);
* model: the aggregator + a depth head per patch token (LayerNorm + Linear → the ``patch²`` log
  ranges of its pixels, reassembled into the image); loss: L1 on log range plus ``si_weight`` × the
  scale-invariant term (per-image std of the log error); AdamW, warmup + cosine, fp32, seeded;
* metrics (:func:`evaluate_depth`): AbsRel, RMSE (m) and δ<1.25 per image, averaged over images,
  for the model and for two baselines fitted on the training pairs: one constant (the median range)
  and the median range of each image row (the ERP's latitude prior: floor and ceiling distances).

Output (``OUT`` = ``--out`` or ``geometry_pretrain.out``)::

    config.resolved.yaml, meta.json       the run (rundir.prepare_run_dir)
    data/{train,val_dev}.npz              the rendered pairs (reused when their key matches)
    checkpoint.pt                         model + optimizer + step every save_every steps (resume)
    panovggt-tiny-depth.safetensors       ``aggregator.*`` (what panovggt_loader reads) + ``depth_head.*``
    metrics.json                          val_dev depth error (model, baselines), config, wall time
                                          (``train`` summed over resumes; the rest this invocation's)
"""

from __future__ import annotations

import io
import logging
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..fileio import atomic_write_bytes, atomic_write_json
from ..policy.range_estimator import (
    DEPTH_MIN_M,
    FORMAT,
    build_depth_model,
    load_depth_model,
    predict_depth,
    predict_log_depth,
    rgb_tensor,
    save_depth_model,
)
from .geometry_data import DepthPairs, benchmark_houses, cached_pairs, digest, render_pairs, split_pairs

__all__ = ["DepthPairs", "PretrainResult", "benchmark_houses", "build_depth_model", "cached_pairs", "depth_loss",
           "depth_metrics", "evaluate_depth", "load_depth_model", "policy_overrides", "predict_depth",
           "predict_log_depth", "render_pairs", "run_geometry_pretrain", "save_depth_model", "train_depth_model"]

log = logging.getLogger(__name__)
Progress = Callable[[int, int, str], None]

CHECKPOINT_FILE = "checkpoint.pt"
METRICS_FILE = "metrics.json"


def weights_name(tiny: bool = True) -> str:
    return "panovggt-tiny-depth.safetensors" if tiny else "panovggt-depth.safetensors"


def policy_overrides(weights: str | Path, *, tiny: bool = True, input_size=(252, 126)) -> list[str]:
    """The ``--set`` overrides that make a policy fuse the pretrained encoder in ``weights`` (frozen)."""
    w, h = input_size
    return ["policy.geometry.encoder=panovggt", f"policy.geometry.tiny={str(bool(tiny)).lower()}",
            f"policy.geometry.checkpoint={weights}", f"policy.geometry.input_size=[{w},{h}]"]


# ---------------------------------------------------------------- model
def aggregator_config(cfg: Any):
    """The aggregator of ``policy.geometry`` (tiny or full size) at its ``input_size``."""
    from ..policy.panovggt import PanoVGGTConfig

    g = cfg.policy.geometry
    w, h = g.input_size
    base = PanoVGGTConfig.tiny() if g.tiny else PanoVGGTConfig()
    if w % base.patch_size or h % base.patch_size:
        raise ConfigError(f"PanoVGGT input {w}x{h} is not a multiple of {base.patch_size}",
                          where="policy.geometry.input_size", fix="use [252, 126] (tiny) or [1036, 518]")
    return base.with_image_size(h, w)


def log_depth(depth):
    """Training target: ``log`` of the range clamped to [DEPTH_MIN_M, DEPTH_MAX_M] (numpy or torch)."""
    from ..policy.geometry import DEPTH_MAX_M

    return np.log(np.clip(depth, DEPTH_MIN_M, DEPTH_MAX_M)) if isinstance(depth, np.ndarray) \
        else depth.clamp(DEPTH_MIN_M, DEPTH_MAX_M).log()


def depth_loss(pred_log, target_log, si_weight: float = 0.5):
    """L1 on log range + ``si_weight`` × the scale-invariant term (per-image std of the log error)."""
    d = (pred_log - target_log).flatten(1)
    l1 = d.abs().mean()
    si = (d.pow(2).mean(1) - d.mean(1).pow(2)).clamp(min=0).add(1e-8).sqrt().mean()
    return l1 + si_weight * si, {"l1": float(l1.detach()), "si": float(si.detach())}


def depth_metrics(pred: np.ndarray, gt: np.ndarray) -> dict[str, float]:
    """AbsRel, RMSE (m) and δ<1.25 of each image over its pixels with ``gt > 0``, averaged over images."""
    pred = np.asarray(pred, dtype=np.float64)
    gt = np.asarray(gt, dtype=np.float64)
    if pred.shape != gt.shape:
        raise ValueError(f"prediction {pred.shape} and ground truth {gt.shape} differ in shape")
    if gt.ndim == 2:
        pred, gt = pred[None], gt[None]
    rows = []
    for p, g in zip(pred.reshape(len(gt), -1), gt.reshape(len(gt), -1)):
        m = g > 0
        p, g = np.maximum(p[m], 1e-6), g[m]
        rows.append((np.mean(np.abs(p - g) / g), math.sqrt(np.mean((p - g) ** 2)),
                     np.mean(np.maximum(p / g, g / p) < 1.25)))
    a = np.asarray(rows)
    return {"abs_rel": float(a[:, 0].mean()), "rmse_m": float(a[:, 1].mean()), "delta1": float(a[:, 2].mean())}


def evaluate_depth(model: Any, pairs: DepthPairs, *, reference: DepthPairs | None = None, batch_size: int = 32,
                   progress: Progress | None = None) -> dict[str, Any]:
    """Depth error of ``model`` on ``pairs``; with ``reference`` (the training pairs) also of the
    constant-median and row-median baselines fitted on it."""
    gt = pairs.depth
    out: dict[str, Any] = {"samples": len(pairs), "houses": sorted({str(h) for h in pairs.house}),
                           "model": depth_metrics(predict_depth(model, pairs.rgb, batch_size, progress), gt)}
    if reference is not None:
        med = float(np.median(reference.depth))
        out["constant_median"] = {**depth_metrics(np.full_like(gt, med), gt), "value_m": med}
        rows = np.median(reference.depth, axis=(0, 2))  # (h,): the median range of each latitude
        out["row_median"] = depth_metrics(np.broadcast_to(rows[None, :, None], gt.shape), gt)
    return out


# ---------------------------------------------------------------- training
def _batch(pairs: DepthPairs, gp: Any, step: int):
    """The batch of ``step`` (seeded by step, so a resumed run draws the same batches), augmented."""
    rng = np.random.default_rng([int(gp.seed), 1, int(step)])
    idx = rng.choice(len(pairs), size=min(gp.batch, len(pairs)), replace=False)
    rgb, depth = pairs.rgb[idx], pairs.depth[idx]
    if gp.augment:  # a yaw roll and a mirror are panoramas of the same place too
        shift = rng.integers(0, rgb.shape[2], len(idx))
        flip = rng.random(len(idx)) < 0.5
        rgb = np.stack([np.roll(r[:, ::-1] if f else r, s, axis=1) for r, s, f in zip(rgb, shift, flip)])
        depth = np.stack([np.roll(d[:, ::-1] if f else d, s, axis=1) for d, s, f in zip(depth, shift, flip)])
    import torch

    return rgb_tensor(rgb), log_depth(torch.from_numpy(np.ascontiguousarray(depth)))


def train_depth_model(model: Any, pairs: DepthPairs, gp: Any, out: Path, *, key: str = "", resume: bool = False,
                      progress: Progress | None = None) -> dict[str, Any]:
    """AdamW + warmup/cosine for ``gp.steps``; checkpoints ``out/checkpoint.pt``; returns losses, time."""
    import torch

    from .optim import lr_factor, warmup_steps

    decay = [p for p in model.parameters() if p.ndim >= 2]
    rest = [p for p in model.parameters() if p.ndim < 2]
    opt = torch.optim.AdamW([{"params": decay, "weight_decay": gp.weight_decay},
                             {"params": rest, "weight_decay": 0.0}], lr=gp.lr)
    total, warm = int(gp.steps), warmup_steps(int(gp.steps), gp.warmup_ratio)
    state = {"step": 0, "losses": [], "train_s": 0.0}
    ck = out / CHECKPOINT_FILE
    if resume and ck.exists():
        saved = torch.load(ck, map_location="cpu", weights_only=True)
        if saved.get("key") != key:
            raise ConfigError(f"{ck} was written by a run with other settings", where=str(ck),
                              fix="resume with the same config, or use another --out (or drop --resume)")
        model.load_state_dict(saved["model"])
        opt.load_state_dict(saved["optimizer"])
        state = {k: saved[k] for k in ("step", "losses", "train_s")}
        log.info("resumed from %s (step %d)", ck, state["step"])
    elif resume:
        log.warning("--resume: no checkpoint in %s; starting from scratch", out)

    def save(step: int, elapsed: float) -> None:
        buf = io.BytesIO()
        torch.save({"key": key, "model": model.state_dict(), "optimizer": opt.state_dict(), "step": step,
                    "losses": state["losses"], "train_s": elapsed}, buf)
        atomic_write_bytes(ck, buf.getvalue())

    model.train()
    t0, start = time.perf_counter(), int(state["step"])
    for step in range(start, total):
        for g in opt.param_groups:
            g["lr"] = gp.lr * lr_factor(step, total, warm)
        x, y = _batch(pairs, gp, step)
        loss, stats = depth_loss(predict_log_depth(model, x), y, gp.si_weight)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), gp.max_grad_norm)
        opt.step()
        state["losses"].append(float(loss.detach()))
        done = step + 1
        elapsed = state["train_s"] + time.perf_counter() - t0
        if done % gp.save_every == 0 or done == total:
            save(done, elapsed)
        if progress and (done % gp.log_every == 0 or done == total or step == start):
            recent = state["losses"][-gp.log_every:]
            progress(done, total, f"train: loss {sum(recent) / len(recent):.4f} (L1 {stats['l1']:.3f}, "
                                  f"SI {stats['si']:.3f}) lr {opt.param_groups[0]['lr']:.2e}")
    state["train_s"] += time.perf_counter() - t0
    state["step"] = total
    return state


@dataclass
class PretrainResult:
    out: Path
    weights: Path
    metrics: dict[str, Any]
    losses: list[float]


def run_geometry_pretrain(loaded: Any, out: str | Path | None = None, *, resume: bool = False,
                          progress: Progress | None = None, command: list[str] | None = None) -> PretrainResult:
    """Render (or reuse) the pairs, train, save the encoder and measure it on val_dev (``metrics.json``)."""
    import torch

    from ..rundir import prepare_run_dir

    cfg = getattr(loaded, "config", loaded)
    gp = cfg.geometry_pretrain
    out = Path(out if out is not None else gp.out)
    t0 = time.perf_counter()
    if hasattr(loaded, "chain"):
        prepare_run_dir(out, loaded, command=command)
    agg_cfg = aggregator_config(cfg)
    size, height = tuple(cfg.policy.geometry.input_size), int(gp.render_height or cfg.sim.erp_height)
    data, keys = {}, {}
    for split, bench, n_houses, per_house in (("train", None, gp.train_houses, gp.train_samples_per_house),
                                              ("val_dev", gp.val_bench, gp.val_houses, gp.val_samples_per_house)):
        data[split], keys[split] = split_pairs(cfg, out, split, bench, n_houses, per_house, size, height, progress)
    train, val = data["train"], data["val_dev"]
    t_data = time.perf_counter() - t0
    recipe = gp.model_dump(mode="json", exclude={"out", "save_every", "log_every", "eval_batch", "val_bench"})
    key = digest({"recipe": recipe, "data": keys, "aggregator": asdict(agg_cfg)})
    torch.manual_seed(int(gp.seed))
    model = build_depth_model(agg_cfg, init_log_depth=float(log_depth(train.depth).mean()))
    state = train_depth_model(model, train, gp, out, key=key, resume=resume, progress=progress)
    weights = save_depth_model(model, out / weights_name(bool(cfg.policy.geometry.tiny)), agg_cfg)
    t1 = time.perf_counter()
    val_m = evaluate_depth(model, val, reference=train, batch_size=gp.eval_batch, progress=progress)
    seen = DepthPairs(train.rgb[: len(val)], train.depth[: len(val)], train.house[: len(val)])
    train_m = evaluate_depth(model, seen, batch_size=gp.eval_batch)
    metrics = {
        "format": FORMAT, "weights": weights.name, "val_dev": val_m,
        "train_subset": {**train_m, "note": "the first pairs of the training set (seen houses)"},
        "train": {"houses": len({str(x) for x in train.house}), "samples": len(train), "steps": state["step"],
                  "loss_first": state["losses"][0] if state["losses"] else None,
                  "loss_last": float(np.mean(state["losses"][-gp.log_every:])) if state["losses"] else None},
        "config": {**gp.model_dump(mode="json"), "input_size": list(size), "render_height": height,
                   "aggregator": asdict(agg_cfg), "train_synthetic_dir": cfg.bench.synthetic_dir,
                   "val_synthetic_dir": (gp.val_bench or cfg.bench).synthetic_dir},
        "wall_time_s": {"data": round(t_data, 2), "train": round(state["train_s"], 2),
                        "eval": round(time.perf_counter() - t1, 2), "total": round(time.perf_counter() - t0, 2)},
        "policy_overrides": policy_overrides(weights, tiny=bool(cfg.policy.geometry.tiny), input_size=size),
    }
    atomic_write_json(out / METRICS_FILE, metrics)
    return PretrainResult(out, weights, metrics, list(state["losses"]))
