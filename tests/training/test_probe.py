"""The input-sensitivity probe: swapping an input the policy reads moves its first action; one it ignores does not."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from panovln_cli.config import load_config
from panovln_cli.policy.base import make_policy
from panovln_cli.policy.model import torch_threads
from panovln_cli.training.collator import Collator
from panovln_cli.training.probe import first_action_logprobs, input_sensitivity


def _items(n=4):
    rng = np.random.default_rng(0)
    return [{"instruction": f"walk to room {i}", "current": rng.integers(0, 255, (120, 240, 3), dtype=np.uint8),
             "history": [rng.integers(0, 255, (60, 120, 3), dtype=np.uint8)],
             "target": ["forward"] * 4, "episode_id": str(i), "step": 1} for i in range(n)]


def test_swaps_move_the_first_action_of_a_random_policy_and_identical_inputs_do_not():
    cfg = load_config("base/cpu", ["policy.horizon=4"]).config
    with torch_threads(1):
        pol = make_policy("panovln", cfg)
        net = pol.network.eval()
        col = Collator(net.backbone, pol.cfg)
        items = _items()
        lp = first_action_logprobs(net, col, items)
        assert lp.shape == (4, 4) and torch.allclose(lp.exp().sum(-1), torch.ones(4))
        res = input_sensitivity(net, col, items)
        assert set(res) == {"current", "history", "instruction"}
        assert res["current"]["kl"] > 0 and res["instruction"]["kl"] > 0
        same = [dict(it, current=items[0]["current"]) for it in items]  # every item sees the same image
        assert input_sensitivity(net, col, same)["current"]["kl"] == pytest.approx(0.0, abs=1e-9)


def test_depth_sectors_average_the_horizon_band_per_azimuth_sector():
    from panovln_cli.training.probe import depth_sectors

    d = np.ones((20, 16))
    d[:, 8:] = np.e - 1  # log1p = 1 on the right half
    s = depth_sectors(d, sectors=4)
    assert s.shape == (4,)
    np.testing.assert_allclose(s, [np.log(2), np.log(2), 1.0, 1.0])
    with pytest.raises(ValueError, match="sectors"):
        depth_sectors(np.ones((20, 15)), sectors=4)


def test_ridge_r2_is_high_for_a_linear_target_and_not_for_noise():
    from panovln_cli.training.probe import ridge_r2

    rng = np.random.default_rng(0)
    x = rng.normal(size=(400, 10))
    y = x[:, :3] @ np.array([[1.0, -2.0], [0.5, 0.0], [0.0, 3.0]])
    assert ridge_r2(x, y, lam=1e-4) > 0.99
    assert ridge_r2(x, rng.normal(size=(400, 2))) < 0.05
    with pytest.raises(ValueError, match="rows"):
        ridge_r2(x[:3], y[:3])


def test_depth_readout_reports_three_r2_values_for_a_depth_policy():
    from panovln_cli.training.probe import depth_readout

    cfg = load_config("base/cpu", ["policy.horizon=4", "policy.geometry.encoder=depth",
                                   "policy.geometry.input_size=[256,128]"]).config
    rng = np.random.default_rng(1)
    items = [dict(it, depth=rng.uniform(0.3, 8.0, (128, 256)).astype(np.float32)) for it in _items(8)]
    with torch_threads(1):
        pol = make_policy("panovln", cfg)
        net = pol.network.eval()
        col = Collator(net.backbone, pol.cfg, geometry=True)
        res = depth_readout(net, col, items, batch=4)
    assert set(res) == {"current_tokens", "answer_layer1", "answer_final"}
    assert all(np.isfinite(v) and v <= 1.0 for v in res.values())
    with pytest.raises(ValueError, match="depth"):
        depth_readout(net, col, _items(8))
