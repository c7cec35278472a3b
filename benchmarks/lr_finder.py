"""Learning-rate range test of a training preset on its own data (issue 14's LR-finder lever).

    python benchmarks/lr_finder.py [--preset smoke/train-tiny-depth-pos] [--steps 300]
        [--min-lr 1e-5] [--max-lr 1e-1] [--set key=value ...] [--png runs/lr-finder.png]
        [--work RUN_DIR]

Fresh random init, the preset's optimizer groups (their LR ratios kept), no schedule; the LR of the
language-model group goes from --min-lr to --max-lr exponentially. Prints the curve by decade, the
minimum, the steepest-descent LR and a suggested cosine peak, with the preset's own LR beside them,
and writes the curve as a PNG. Numbers, never assertions.
"""

from __future__ import annotations

import argparse
import math
import pathlib


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="smoke/train-tiny-depth-pos")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--min-lr", type=float, default=1e-5)
    ap.add_argument("--max-lr", type=float, default=1e-1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--png", default="runs/lr-finder.png")
    ap.add_argument("--work", default="runs/lr-finder", help="where recovery roll-outs are cached (reuse a run's)")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    a = ap.parse_args()

    import torch

    from panovln_cli.config import load_config
    from panovln_cli.training.api import build_policy, optimizer_step, policy_loss, prepare_data
    from panovln_cli.training.collator import Collator
    from panovln_cli.training.distributed import DistInfo
    from panovln_cli.training.lr_finder import lr_sweep
    from panovln_cli.training.optim import make_optimizer

    cfg = load_config(a.preset, a.overrides).config
    _, samples, dataset = prepare_data(cfg, pathlib.Path(a.work), DistInfo())
    torch.manual_seed(a.seed)
    _, net = build_policy(cfg)
    net.train()
    collate = Collator(net.backbone, cfg.policy)
    opt = make_optimizer(net, cfg.train, "cpu")
    ref = max(range(len(opt.param_groups)), key=lambda i: opt.param_groups[i]["lr"])
    preset_lr = opt.param_groups[ref]["lr"]
    dl = torch.utils.data.DataLoader(dataset, batch_size=cfg.train.per_device_batch, shuffle=True, collate_fn=collate,
                                     generator=torch.Generator().manual_seed(a.seed), drop_last=True)

    def batches():
        while True:
            yield from dl

    def step(b):
        return optimizer_step(net, opt, policy_loss(net, b)[0], cfg.train.max_grad_norm)

    def progress(i, n, lr, sm):
        if i % 25 == 0 or i == n:
            print(f"  {i}/{n}  lr {lr:.2e}  smoothed loss {sm:.3f}", flush=True)

    print(f"preset {a.preset}: {len(samples)} samples, batch {cfg.train.per_device_batch}, {len(opt.param_groups)} "
          f"optimizer groups; sweeping the largest group's LR (preset {preset_lr:.1e}) {a.min_lr:.0e} -> {a.max_lr:.0e}")
    sweep = lr_sweep(opt, step, batches(), min_lr=a.min_lr, max_lr=a.max_lr, steps=a.steps, reference_group=ref,
                     progress=progress)
    print("\nsmoothed loss by LR decade:")
    for d in range(math.floor(math.log10(a.min_lr)), math.ceil(math.log10(a.max_lr)) + 1):
        for k in (1, 3):
            lr = k * 10.0 ** d
            i = min(range(len(sweep.lrs)), key=lambda j: abs(math.log(sweep.lrs[j] / lr)))
            if abs(math.log10(sweep.lrs[i] / lr)) < 0.1:
                print(f"  {lr:.0e}: {sweep.smoothed[i]:.3f}")
    best_lr, best_loss = sweep.best()
    print(f"minimum smoothed loss {best_loss:.3f} at lr {best_lr:.2e}; steepest descent at {sweep.steepest():.2e}; "
          f"diverged at {sweep.diverged_at:.2e}" if sweep.diverged_at else "no divergence in range")
    print(f"suggested cosine peak: {sweep.suggestion():.2e} (the preset uses {preset_lr:.1e})")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.semilogx(sweep.lrs, sweep.losses, alpha=0.3, label="loss")
    ax.semilogx(sweep.lrs, sweep.smoothed, label="smoothed")
    ax.axvline(preset_lr, color="k", ls="--", lw=1, label=f"preset {preset_lr:.0e}")
    ax.axvline(sweep.suggestion(), color="g", ls=":", lw=1, label=f"suggested {sweep.suggestion():.1e}")
    ax.set_xlabel("language-model learning rate")
    ax.set_ylabel("Eq. 1 loss")
    ax.set_title(f"LR range test: {a.preset}")
    ax.set_ylim(top=min(max(sweep.smoothed[:5]) * 1.5, max(sweep.losses)))
    ax.legend(fontsize=8)
    fig.tight_layout()
    pathlib.Path(a.png).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.png, dpi=120)
    print(f"figure: {a.png}")


if __name__ == "__main__":
    main()
