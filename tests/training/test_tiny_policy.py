"""The trainer on the real tiny policy (tiny Qwen3.5 from the transformers classes): loss goes down,
checkpoints load with from_pretrained, and --resume reproduces the uninterrupted loss sequence."""

import numpy as np
import pytest
import torch

from panovln_cli.config import load_config
from panovln_cli.policy.model import PanoVLNPolicy
from panovln_cli.training import checkpoint as ckpt
from panovln_cli.training.api import load_policy_weights, policy_loss
from panovln_cli.training.collator import Collator
from panovln_cli.training.dataset import InMemoryDataset
from panovln_cli.training.trainer import Trainer

H = 4


def _cfg():
    return load_config("smoke/train-tiny", [
        f"policy.horizon={H}", "policy.history_max_frames=1", "policy.current_erp_size=[128,64]",
        "policy.history_erp_size=[64,32]", "train.per_device_batch=2", "train.effective_batch=2",
        "train.max_steps=4", "train.save_every=2", "train.log_every=1", "train.num_workers=0",
        "train.warmup_ratio=0.0"]).config


def _items(n=8):
    rng = np.random.default_rng(0)
    words = ["stop", "forward", "left", "right"]
    out = []
    for i in range(n):
        img = np.full((64, 128, 3), 40 * (i % 4), dtype=np.uint8)
        tgt = [words[i % 4]] * H
        out.append({"instruction": f"walk to the {['kitchen', 'door', 'bed', 'sofa'][i % 4]}", "current": img,
                    "history": [rng.integers(0, 255, (32, 64, 3), dtype=np.uint8)], "target": tgt})
    return out


def _trainer(cfg, out, progress=None):
    torch.manual_seed(0)
    policy = PanoVLNPolicy.from_config(cfg)
    net = policy.network
    return Trainer(model=net, dataset=InMemoryDataset(_items()), collate=Collator(net.backbone, cfg.policy),
                   loss_fn=policy_loss, train_cfg=cfg.train, out=out, save_model=policy,
                   load_model=load_policy_weights(cfg), progress=progress), policy


@pytest.mark.slow
def test_tiny_policy_trains_checkpoints_and_resumes(tmp_path):
    cfg = _cfg()
    t, policy = _trainer(cfg, tmp_path / "full")
    full = t.run()
    assert full.steps == 4 and len(full.losses) == 4
    assert full.losses[-1] < full.losses[0]
    final = tmp_path / "full" / "final"
    loaded = PanoVLNPolicy.from_pretrained(str(final), runtime=cfg.policy)
    for (n, a), (_, b) in zip(policy.network.state_dict().items(), loaded.network.state_dict().items()):
        assert torch.equal(a.cpu(), b.cpu()), n

    class Crash(Exception):
        pass

    def boom(done, total, info):
        if done == 3:
            raise Crash

    t2, _ = _trainer(cfg, tmp_path / "part", progress=boom)
    with pytest.raises(Crash):
        t2.run()
    assert ckpt.latest_checkpoint(tmp_path / "part").name == "step-000002"
    t3, resumed = _trainer(cfg, tmp_path / "part")
    res = t3.run(resume=True)
    assert res.losses == full.losses[2:]
    for (n, a), (_, b) in zip(policy.network.state_dict().items(), resumed.network.state_dict().items()):
        assert torch.equal(a, b), n


@pytest.mark.parametrize("backbone", ["qwen3_5", "qwen3_5+linear", "qwen3_vl", "qwen2_5_vl"])
def test_policy_loss_on_kept_columns_equals_the_full_logits_loss_and_grads(backbone):
    """policy_loss keeps logits only where they score a label and drops the right-padding mask (causal
    attention suffices); loss, stats and gradients equal the loss on the full-sequence logits with the
    mask (and HF's next-token shift), on a right-padded batch of unequal lengths, for every backbone."""
    from panovln_cli.training.api import causal_only
    from panovln_cli.training.loss import action_sequence_loss, scored_columns

    cfg = load_config("smoke/train-tiny", [f"policy.horizon={H}", "policy.history_max_frames=1",
                                           "policy.current_erp_size=[128,64]", "policy.history_erp_size=[64,32]",
                                           f"policy.backbone={backbone.split('+')[0]}",
                                           *(["policy.tiny_size.text_head_dim=null"] if backbone == "qwen2_5_vl" else []),
                                           *(["policy.tiny_size.linear_attention=true"] if "+linear" in backbone else []),
                                           ]).config
    torch.manual_seed(0)
    net = PanoVLNPolicy.from_config(cfg).network
    items = _items(3)
    items[1]["instruction"] = "walk down the long corridor past the kitchen and the sofa, then stop at the door"
    batch = Collator(net.backbone, cfg.policy)(items)
    keep = scored_columns(batch["labels"])
    assert 0 < len(keep) < batch["labels"].shape[1] - 1
    assert bool((batch["attention_mask"] == 0).any()) and causal_only(batch)["attention_mask"] is None
    left = {**batch, "attention_mask": batch["attention_mask"].flip(1)}
    assert causal_only(left) is left  # left padding keeps its mask

    loss, stats = policy_loss(net, batch)
    loss.backward()
    grads = {n: p.grad.clone() for n, p in net.named_parameters() if p.grad is not None}
    net.zero_grad(set_to_none=True)
    full = net(batch)
    assert full.logits.shape[1] == batch["labels"].shape[1]
    ref = action_sequence_loss(full.logits, batch["labels"], batch["action_positions"], horizon=batch["horizon"])
    torch.testing.assert_close(loss, ref.loss, rtol=1e-5, atol=1e-6)
    assert stats["first_acc"] == pytest.approx(float(ref.correct[:, 0].float().mean()))
    ref.loss.backward()
    assert grads
    for n, p in net.named_parameters():
        if n in grads:
            torch.testing.assert_close(grads[n], p.grad, rtol=1e-4, atol=1e-6, msg=n)
