"""Does the goal-room head generalise? Its accuracy on training states and on unseen houses (issue 14).

    python benchmarks/probe_goal_room.py CHECKPOINT --run RUN_DIR [--preset smoke/train-tiny-depth-pos]
        [--items 600] [--split val_dev] [--bench-dir data/synthetic] [--cache /tmp/probe-goal-room]

A checkpoint trained with ``policy.goal_room_head`` (``train.goal_room_weight`` > 0) predicts, from the hidden
state that predicts the first action, whether the agent stands inside the instruction's goal room. This
prints the head's accuracy, balanced accuracy and the positive rate on ``--items`` states (seeded) of the
training data cached in ``RUN_DIR`` and on the expert states of ``--split`` of the benchmark in
``--bench-dir`` (houses nobody trained on; their frames are rendered into ``--cache``). Numbers, never
assertions.
"""

from __future__ import annotations

import argparse
import json
import random
from pathlib import Path


def head_scores(pol, items, batch: int = 32) -> dict[str, float]:
    import torch

    from panovln_cli.training.collator import Collator

    net = pol.network.eval()
    col = Collator(net.backbone, pol.cfg, geometry=net.uses_geometry)
    pred, gold = [], []
    with torch.no_grad():
        for i in range(0, len(items), batch):
            b = col(items[i:i + batch])
            out = net(b, logits_to_keep=torch.tensor([0]))
            pred += (out.goal_room_logit > 0).float().tolist()
            gold += b["goal_room"].tolist()
    tp = sum(p == 1 and g == 1 for p, g in zip(pred, gold))
    tn = sum(p == 0 and g == 0 for p, g in zip(pred, gold))
    pos = sum(g == 1 for g in gold)
    neg = len(gold) - pos
    return {"states": len(gold), "positive_rate": round(pos / len(gold), 3),
            "accuracy": round((tp + tn) / len(gold), 3),
            "balanced_accuracy": round(0.5 * (tp / max(pos, 1) + tn / max(neg, 1)), 3)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("checkpoint")
    ap.add_argument("--run", required=True, help="the training run directory whose cached data to use")
    ap.add_argument("--preset", default="smoke/train-tiny-depth-pos")
    ap.add_argument("--items", type=int, default=600)
    ap.add_argument("--split", default="val_dev")
    ap.add_argument("--bench-dir", default="data/synthetic")
    ap.add_argument("--cache", default="/tmp/probe-goal-room")
    a = ap.parse_args()

    import torch

    from panovln_cli.config import load_config
    from panovln_cli.config.sections.bench import BenchConfig
    from panovln_cli.policy.model import PanoVLNPolicy
    from panovln_cli.training.api import prepare_data
    from panovln_cli.training.distributed import DistInfo

    torch.set_num_threads(1)
    on = ["policy.goal_room_head=true", "train.goal_room_weight=1.0"]
    cfg = load_config(a.preset, on).config
    _, _, ds = prepare_data(cfg, Path(a.run), DistInfo())
    train_items = [ds[i] for i in random.Random(3).sample(range(len(ds)), min(a.items, len(ds)))]
    ref = BenchConfig()  # the default benchmark's settings (its val_dev houses)
    held = load_config(a.preset, on + [f"train.data=[synthetic:{a.split}]", "train.recovery_rollouts=0",
                                       f"train.frame_cache_dir={a.cache}"]).config
    held = held.model_copy(update={"bench": ref.model_copy(update={"synthetic_dir": a.bench_dir})})
    _, _, hds = prepare_data(held, Path(a.cache), DistInfo())
    held_items = [hds[i] for i in random.Random(3).sample(range(len(hds)), min(a.items, len(hds)))]
    pol = PanoVLNPolicy.from_pretrained(a.checkpoint, runtime=cfg.policy)
    if pol.network.goal_room_head is None:
        raise SystemExit(f"{a.checkpoint} has no goal-room head (trained without policy.goal_room_head)")
    print(json.dumps({"checkpoint": a.checkpoint, "train": head_scores(pol, train_items),
                      a.split: head_scores(pol, held_items)}), flush=True)


if __name__ == "__main__":
    main()
