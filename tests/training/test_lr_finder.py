"""LR range test on a least-squares toy with a known stable range (plain SGD diverges above 2/L)."""

import math

import pytest

torch = pytest.importorskip("torch")

from panovln_cli.training.lr_finder import lr_sweep


def _toy():
    torch.manual_seed(0)
    x = torch.randn(256, 8)
    w_true = torch.randn(8, 1)
    y = x @ w_true
    lin = torch.nn.Linear(8, 1, bias=False)
    slow = torch.nn.Linear(1, 1, bias=False)
    opt = torch.optim.SGD([{"params": lin.parameters(), "lr": 1.0}, {"params": slow.parameters(), "lr": 0.1}])

    def step(idx):
        opt.zero_grad()
        loss = ((lin(x[idx]) - y[idx]) ** 2).mean() + 0 * slow.weight.sum()
        loss.backward()
        opt.step()
        return loss.item()

    def batches():
        g = torch.Generator().manual_seed(1)
        while True:
            yield torch.randint(0, 256, (32,), generator=g)

    # Hessian 2·E[x xᵀ] ≈ 2·I: gradient descent is stable for lr < ~1
    return opt, step, batches()


def test_sweep_finds_the_stable_range_stops_on_divergence_and_keeps_group_ratios():
    opt, step, batches = _toy()
    seen_ratio = []
    sweep = lr_sweep(opt, lambda b: (seen_ratio.append(opt.param_groups[1]["lr"] / opt.param_groups[0]["lr"]),
                                     step(b))[1], batches, min_lr=1e-4, max_lr=100.0, steps=200)
    assert all(r == pytest.approx(0.1) for r in seen_ratio)
    assert sweep.diverged_at is not None and 0.5 < sweep.diverged_at < 100.0
    best_lr, best_loss = sweep.best()
    assert 1e-2 < best_lr < 5.0 and best_loss < sweep.smoothed[0] / 10
    assert 1e-3 < sweep.steepest() <= best_lr
    assert sweep.suggestion() <= best_lr / 10 + 1e-12
    assert [g["lr"] for g in opt.param_groups] == [1.0, 0.1]  # restored
    assert all(math.isfinite(v) for v in sweep.smoothed)


def test_bad_range_is_refused():
    opt, step, batches = _toy()
    with pytest.raises(ValueError):
        lr_sweep(opt, step, batches, min_lr=1.0, max_lr=0.1, steps=10)
