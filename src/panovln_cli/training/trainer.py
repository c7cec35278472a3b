"""The training loop: Appendix A's recipe, DDP/FSDP, rank-0 logging, atomic checkpoints, exact resume.

The loop is model-agnostic: it takes the policy module, a map-style dataset, a collate function
and ``loss_fn(model, batch) -> (loss, stats)``. Data order is a pure function of (seed, epoch,
rank), so the data position (epoch, micro-batch) plus the model/optimizer/scheduler/RNG states
make ``resume`` continue with exactly the loss sequence of an uninterrupted run.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..fileio import JsonlAppender
from . import checkpoint as ckpt
from .distributed import DistInfo, all_reduce_mean, barrier, shard_indices, unwrap, wrap_model
from .optim import freeze_frozen, make_optimizer, make_scheduler, warmup_steps

log = logging.getLogger(__name__)
METRICS_FILE = "metrics.jsonl"
FINAL_DIR = "final"

Progress = Callable[[int, int, str], None]


@dataclass
class BatchPlan:
    per_device_batch: int
    grad_accum: int
    world_size: int
    effective_batch: int
    requested: int
    adjusted: bool = False
    message: str = ""


def plan_batches(train_cfg: Any, world_size: int) -> BatchPlan:
    """effective = per-device × accumulation × world; adjust accumulation to hit ``effective_batch``."""
    bs, acc = train_cfg.per_device_batch, train_cfg.grad_accum
    want = train_cfg.effective_batch
    eff = bs * acc * world_size
    adjusted = False
    msg = f"effective batch {eff} = {bs} per device x {acc} accumulation x {world_size} processes"
    if eff != want:
        if train_cfg.auto_accum:
            acc = max(1, round(want / (bs * world_size)))
            eff = bs * acc * world_size
            adjusted = True
            msg = (f"effective batch {eff} = {bs} per device x {acc} accumulation x {world_size} processes "
                   f"(accumulation adjusted from {train_cfg.grad_accum} to approach train.effective_batch={want})")
        if eff != want:
            msg += f"; WARNING: differs from train.effective_batch={want}"
    return BatchPlan(bs, acc, world_size, eff, want, adjusted, msg)


def to_device(obj: Any, device: str) -> Any:
    import torch

    if isinstance(obj, torch.Tensor):
        return obj.to(device, non_blocking=True)
    if isinstance(obj, dict):
        return {k: to_device(v, device) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(to_device(v, device) for v in obj)
    return obj


def seed_everything(seed: int) -> None:
    import random

    import numpy as np
    import torch

    random.seed(seed)
    np.random.seed(seed % (2**32))
    torch.manual_seed(seed)


def enable_gradient_checkpointing(model: Any) -> bool:
    """On the model, else its inner HF model (``.vlm``); False when neither supports it."""
    for m in (model, getattr(model, "vlm", None)):
        if m is not None and hasattr(m, "gradient_checkpointing_enable"):
            try:
                m.gradient_checkpointing_enable(gradient_checkpointing_kwargs={"use_reentrant": False})
            except TypeError:
                m.gradient_checkpointing_enable()
            return True
    log.warning("train.gradient_checkpointing: the model does not support it; continuing without")
    return False


@dataclass
class TrainResult:
    steps: int
    total_steps: int
    losses: list[float] = field(default_factory=list)  # per optimizer step, from this process's run
    final_dir: Path | None = None
    metrics_path: Path | None = None
    samples_per_s: float = 0.0
    plan: BatchPlan | None = None


class Trainer:
    def __init__(self, *, model: Any, dataset: Any, collate: Callable, loss_fn: Callable,
                 train_cfg: Any, out: str | Path, dist: DistInfo | None = None, device: str = "cpu",
                 progress: Progress | None = None, save_model: Callable | None = None,
                 load_model: Callable[[Any, Path], None] | None = None,
                 extra_files: Callable[[Path], None] | None = None, curriculum: Any = None):
        self.model = model
        self.dataset = dataset
        self.collate = collate
        self.loss_fn = loss_fn
        self.cfg = train_cfg
        self.out = Path(out)
        self.dist = dist or DistInfo(device=device)
        self.device = device
        self.progress = progress
        self.save_model = save_model  # object with save_pretrained (the policy), default: the model
        self.load_model = load_model or ckpt.load_model_files  # (model, dir) -> weights loaded in place
        self.extra_files = extra_files
        self.curriculum = curriculum  # training.curriculum.Curriculum: its steps' batches replace the epochs'
        self.plan = plan_batches(train_cfg, self.dist.world_size)

    # ----------------------------------------------------------------- schedule
    def micro_batches(self, epoch: int) -> list[list[int]]:
        idx = shard_indices(len(self.dataset), epoch=epoch, seed=self.cfg.seed, rank=self.dist.rank,
                            world_size=self.dist.world_size)
        bs = self.plan.per_device_batch
        ga = self.plan.grad_accum
        n = (len(idx) // bs // ga) * ga  # drop the incomplete step
        batches = [idx[i * bs:(i + 1) * bs] for i in range(n)]
        cur = self.curriculum
        if cur is not None:
            first = epoch * (n // ga)  # optimizer step of this epoch's first batch
            for j in range(min(n, max(0, cur.steps - first) * ga)):
                batches[j] = cur.batch(first + j // ga, j % ga, bs, self.dist.rank)
        return batches

    def steps_per_epoch(self) -> int:
        per_rank = math.ceil(len(self.dataset) / self.dist.world_size)
        return per_rank // self.plan.per_device_batch // self.plan.grad_accum

    def total_steps(self) -> int:
        spe = self.steps_per_epoch()
        if self.cfg.max_steps is not None:
            return int(self.cfg.max_steps)
        if spe == 0:
            raise ConfigError(f"{len(self.dataset)} training samples are fewer than one optimizer step "
                              f"({self.plan.effective_batch} samples)", where="train.effective_batch",
                              fix="lower train.per_device_batch / train.effective_batch or add data")
        return max(1, int(math.ceil(self.cfg.epochs * spe)))

    # ----------------------------------------------------------------- helpers
    def _autocast(self):
        import torch

        p = self.cfg.precision
        if p == "fp32":
            return contextlib.nullcontext()
        dtype = torch.bfloat16 if p == "bf16" else torch.float16
        dev = "cuda" if self.device.startswith("cuda") else "cpu"
        return torch.autocast(dev, dtype=dtype)

    def _loader(self, batches: list[list[int]]):
        import torch

        if not batches:
            return iter(())
        nw = self.cfg.num_workers
        return iter(torch.utils.data.DataLoader(
            self.dataset, batch_sampler=batches, collate_fn=self.collate, num_workers=nw,
            pin_memory=self.device.startswith("cuda"), persistent_workers=False,
            prefetch_factor=4 if nw > 0 else None))

    def _full_params(self, wrapped: Any):
        """Context in which the unwrapped module holds the full parameters (FSDP: gathered on rank 0)."""
        if self.cfg.distributed == "fsdp" and self.dist.enabled:
            from torch.distributed.fsdp import FullyShardedDataParallel as FSDP

            return FSDP.summon_full_params(wrapped, writeback=False, rank0_only=True, offload_to_cpu=True)
        return contextlib.nullcontext()

    def _full_params_writeback(self, wrapped: Any):
        if self.cfg.distributed == "fsdp" and self.dist.enabled:
            from torch.distributed.fsdp import FullyShardedDataParallel as FSDP

            return FSDP.summon_full_params(wrapped, writeback=True)
        return contextlib.nullcontext()

    def _optim_state(self, wrapped: Any, opt: Any) -> dict:
        if self.cfg.distributed == "fsdp" and self.dist.enabled:
            from torch.distributed.fsdp import FullyShardedDataParallel as FSDP

            return FSDP.optim_state_dict(wrapped, opt)
        return opt.state_dict()

    def _save(self, wrapped: Any, opt: Any, sched: Any, step: int, epoch: int, micro: int) -> Path | None:
        optim_sd = self._optim_state(wrapped, opt)
        path = None
        with self._full_params(wrapped):
            if self.dist.is_main:
                state = {"step": step, "epoch": epoch, "micro": micro, "optimizer": optim_sd,
                         "scheduler": sched.state_dict(), "rng": ckpt.rng_state(),
                         "world_size": self.dist.world_size, "plan": self.plan.__dict__}
                path = ckpt.save_checkpoint(self.out, step, self.save_model or unwrap(wrapped), state,
                                            keep=self.cfg.keep_checkpoints, extra_files=self.extra_files)
        barrier(self.dist)
        return path

    def _restore(self, wrapped: Any, opt: Any, sched: Any) -> tuple[int, int, int]:
        path = ckpt.latest_checkpoint(self.out)
        if path is None:
            log.warning("--resume: no checkpoint under %s; starting from scratch", self.out)
            return 0, 0, 0
        state = ckpt.load_trainer_state(path)
        if state.get("world_size", 1) != self.dist.world_size:
            raise ConfigError(f"checkpoint {path} was written with {state.get('world_size')} processes, "
                              f"this run has {self.dist.world_size}", where="--nproc-per-node",
                              fix="resume with the same number of processes (the data order depends on it)")
        with self._full_params_writeback(wrapped):
            self.load_model(unwrap(wrapped), path)
        if self.cfg.distributed == "fsdp" and self.dist.enabled:
            from torch.distributed.fsdp import FullyShardedDataParallel as FSDP

            opt.load_state_dict(FSDP.optim_state_dict_to_load(wrapped, opt, state["optimizer"]))
        else:
            opt.load_state_dict(state["optimizer"])
        sched.load_state_dict(state["scheduler"])
        ckpt.set_rng_state(state["rng"])
        log.info("resumed from %s (step %d)", path, state["step"])
        return int(state["step"]), int(state["epoch"]), int(state["micro"])

    def _write_final(self, wrapped: Any) -> Path | None:
        with self._full_params(wrapped):
            return self._write_final_inner(wrapped)

    def _write_final_inner(self, wrapped: Any) -> Path | None:
        final = None
        if self.dist.is_main:
            final = self.out / FINAL_DIR
            tmp = self.out / f".tmp-{FINAL_DIR}-{os.getpid()}"
            if tmp.exists():
                shutil.rmtree(tmp)
            tmp.mkdir(parents=True)
            ckpt.save_model_files(self.save_model or unwrap(wrapped), tmp)
            if self.extra_files is not None:
                self.extra_files(tmp)
            if final.exists():
                shutil.rmtree(final)
            os.replace(tmp, final)
        barrier(self.dist)
        return final

    def _tensorboard(self):
        """The run's tracker (train.tracker; train.tensorboard=true means tensorboard), rank 0 only."""
        from ..tracking import Tracker, open_tracker, train_tracker_kind

        kind = train_tracker_kind(self.cfg)
        if kind == "none" or not self.dist.is_main:
            return None
        cfg = self.cfg.model_dump(mode="json") if hasattr(self.cfg, "model_dump") else None
        tracker: Tracker = open_tracker(kind, self.out, job="train",
                                        project=getattr(self.cfg, "tracker_project", "panovln"), config=cfg)
        return tracker

    # ----------------------------------------------------------------- loop
    def run(self, *, resume: bool = False) -> TrainResult:
        import torch

        self.out.mkdir(parents=True, exist_ok=True)
        seed_everything(self.cfg.seed)
        freeze_frozen(self.model)
        if self.cfg.gradient_checkpointing:
            enable_gradient_checkpointing(self.model)
        self.model.to(self.device)
        self.model.train()
        wrapped = wrap_model(self.model, self.dist, self.cfg.distributed)
        opt = make_optimizer(wrapped, self.cfg, self.device)
        total = self.total_steps()
        sched = make_scheduler(opt, total, self.cfg)
        step, epoch, micro = self._restore(wrapped, opt, sched) if resume else (0, 0, 0)
        metrics = JsonlAppender(self.out / METRICS_FILE) if self.dist.is_main else None
        tb = self._tensorboard()
        start_info = {"event": "start", "step": step, "total_steps": total, "samples": len(self.dataset),
                      "effective_batch": self.plan.effective_batch, "per_device_batch": self.plan.per_device_batch,
                      "grad_accum": self.plan.grad_accum, "world_size": self.dist.world_size,
                      "warmup_steps": warmup_steps(total, self.cfg.warmup_ratio), "resumed": bool(resume),
                      "device": self.device, "precision": self.cfg.precision}
        log.info("%s; %d optimizer steps", self.plan.message, total)
        if metrics:
            metrics.write(start_info)
        result = TrainResult(steps=step, total_steps=total, plan=self.plan,
                             metrics_path=self.out / METRICS_FILE)
        t_run, n_run = time.perf_counter(), 0
        try:
            while step < total:
                batches = self.micro_batches(epoch)
                if micro >= len(batches):
                    if not batches:
                        raise ConfigError("this process has no complete optimizer step of data",
                                          where="train.per_device_batch", fix="use a smaller batch")
                    epoch, micro = epoch + 1, 0
                    continue
                it = self._loader(batches[micro:])
                while step < total and micro + self.plan.grad_accum <= len(batches):
                    t0 = time.perf_counter()
                    losses, stats_acc, n_samples = [], {}, 0
                    for k in range(self.plan.grad_accum):
                        batch = to_device(next(it), self.device)
                        last = k == self.plan.grad_accum - 1
                        sync = contextlib.nullcontext() if (last or not self.dist.enabled) else wrapped.no_sync()
                        with sync:
                            with self._autocast():
                                loss, stats = self.loss_fn(wrapped, batch)
                            (loss / self.plan.grad_accum).backward()
                        losses.append(float(loss.detach()))
                        for key, v in stats.items():
                            stats_acc[key] = stats_acc.get(key, 0.0) + float(v) / self.plan.grad_accum
                        n_samples += len(batches[micro + k])
                    micro += self.plan.grad_accum
                    gnorm = torch.nn.utils.clip_grad_norm_(
                        [p for p in wrapped.parameters() if p.requires_grad], self.cfg.max_grad_norm)
                    lrs = {g["group"] if "group" in g else str(i): g["lr"] for i, g in enumerate(opt.param_groups)}
                    opt.step()
                    sched.step()
                    opt.zero_grad(set_to_none=True)
                    step += 1
                    dt = time.perf_counter() - t0
                    n_run += n_samples * self.dist.world_size
                    loss_mean = all_reduce_mean(sum(losses) / len(losses), self.dist)
                    result.losses.append(loss_mean)
                    rec = {"event": "step", "step": step, "epoch": epoch, "loss": loss_mean,
                           "grad_norm": float(gnorm), "lr": lrs, "step_s": dt,
                           "samples_per_s": n_samples * self.dist.world_size / max(dt, 1e-9),
                           **{k: all_reduce_mean(v, self.dist) for k, v in stats_acc.items()}}
                    if metrics and (step % self.cfg.log_every == 0 or step == total or step == 1):
                        metrics.write(rec)
                    if tb is not None:
                        tb.log({"train/" + k: v for k, v in rec.items() if k not in ("event", "step")}, step)
                    if self.progress:
                        self.progress(step, total, f"train: loss {loss_mean:.4f}")
                    if step % self.cfg.save_every == 0 or step == total:
                        self._save(wrapped, opt, sched, step, epoch, micro)
                if micro + self.plan.grad_accum > len(batches):
                    epoch, micro = epoch + 1, 0
            result.final_dir = self._write_final(wrapped)
        finally:
            if metrics:
                elapsed = time.perf_counter() - t_run
                metrics.write({"event": "end", "step": step, "elapsed_s": elapsed,
                               "samples_per_s": n_run / max(elapsed, 1e-9)})
                metrics.close()
            if tb is not None:
                tb.summary({"train/steps": step, "train/samples_per_s": n_run / max(time.perf_counter() - t_run, 1e-9)})
                tb.finish()
        result.steps = step
        result.samples_per_s = n_run / max(time.perf_counter() - t_run, 1e-9)
        return result
