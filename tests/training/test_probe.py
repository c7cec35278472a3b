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
