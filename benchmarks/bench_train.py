"""Training throughput of the tiny CPU preset, and data-loader throughput alone.

    python benchmarks/bench_train.py [--preset smoke/train-tiny] [--steps 10] [--batches 20]
        [--frames runs/frames-tiny] [--workers 0 1 2]

Prints (1) model consumption: samples/s of full optimizer steps (forward + backward + AdamW) on
pre-collated batches, (2) loader throughput: samples/s of DataLoader(TrainDataset, Collator) —
PNG decode, image preparation, processor, tokenisation, padding — for each worker count, and
(3) their ratio (target: loader >= 3x the model, so the loader never starves an accelerator).
Frames come from the cache (rendered first when missing). Numbers, never assertions.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
import types


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="smoke/train-tiny")
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--batches", type=int, default=20)
    ap.add_argument("--frames", default="runs/frames-tiny")
    ap.add_argument("--workers", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    a = ap.parse_args()

    import torch

    from panovln_cli.config import load_config
    from panovln_cli.policy.patch_embed import _linear_forward
    from panovln_cli.training.api import build_policy, optimizer_step, policy_loss, prepare_data
    from panovln_cli.training.collator import Collator
    from panovln_cli.training.distributed import DistInfo
    from panovln_cli.training.loss import action_sequence_loss
    from panovln_cli.training.optim import make_optimizer

    cfg = load_config(a.preset, [f"train.frame_cache_dir={a.frames}", *a.overrides]).config
    dist = DistInfo()
    t0 = time.perf_counter()
    _, samples, dataset = prepare_data(cfg, __import__("pathlib").Path("runs/bench-train"), dist)
    print(f"data: {len(samples)} samples, frame cache ready in {time.perf_counter() - t0:.1f}s")
    policy, net = build_policy(cfg)
    collate = Collator(net.backbone, cfg.policy)
    bs = cfg.train.per_device_batch
    print(f"preset {a.preset}: batch {bs}, H={cfg.policy.horizon}, history {cfg.policy.history_max_frames}, "
          f"current {tuple(cfg.policy.current_erp_size)}, torch threads {torch.get_num_threads()}, cpus {os.cpu_count()}")

    # (2) loader alone
    loader_rate = {}
    for w in a.workers:
        dl = torch.utils.data.DataLoader(dataset, batch_size=bs, shuffle=True, collate_fn=collate, num_workers=w,
                                         generator=torch.Generator().manual_seed(0),
                                         prefetch_factor=4 if w else None)
        it = iter(dl)
        next(it)  # worker start-up excluded
        t = time.perf_counter()
        n = 0
        for _ in range(a.batches):
            try:
                b = next(it)
            except StopIteration:
                break
            n += b["input_ids"].shape[0]
        loader_rate[w] = n / (time.perf_counter() - t)
        print(f"loader: {w} workers: {loader_rate[w]:.1f} samples/s")

    # (1) model consumption on pre-collated batches
    batches = [collate([dataset[(i * bs + j) % len(dataset)] for j in range(bs)]) for i in range(a.steps + 1)]
    net.train()
    opt = make_optimizer(net, cfg.train, "cpu")

    def step(b):
        optimizer_step(net, opt, policy_loss(net, b)[0], cfg.train.max_grad_norm)

    def reference_step(b):  # before the fast paths: Conv3d patch embedding, logits and HF loss everywhere
        out = net(b)
        res = action_sequence_loss(out.logits, b["labels"], b["action_positions"], horizon=b["horizon"])
        optimizer_step(net, opt, res.loss, cfg.train.max_grad_norm)

    embeds = [m for m in net.modules() if getattr(m, "_panovln_linear", False)]

    def use_conv(on: bool):
        for m in embeds:
            m.forward = types.MethodType(type(m).forward, m) if on else types.MethodType(_linear_forward, m)

    step(batches[0])  # warm-up
    times = {"fast": [], "reference": []}
    for b in batches[1:]:  # interleaved, so machine load hits both alike
        for name in ("fast", "reference"):
            use_conv(name == "reference")
            t = time.perf_counter()
            (step if name == "fast" else reference_step)(b)
            times[name].append(time.perf_counter() - t)
    use_conv(False)
    med = {k: statistics.median(v) for k, v in times.items()}
    model_rate = bs / med["fast"]
    print(f"model: {model_rate:.2f} samples/s (median {med['fast']:.3f} s/step wall over {a.steps} steps)")
    print(f"reference step (Conv3d patch embedding, full-sequence logits + HF loss): median {med['reference']:.3f} "
          f"s/step; fast paths {med['reference'] / med['fast']:.2f}x faster in the same run")
    best = max(loader_rate.values()) if loader_rate else 0.0
    print(f"loader/model ratio: {best / model_rate:.1f}x (best loader {best:.1f} samples/s; target >= 3x)")
    load1 = os.getloadavg()[0]
    print(f"load average during the run: {load1:.1f} on {os.cpu_count()} cores (shared machines inflate wall times)")


if __name__ == "__main__":
    main()
