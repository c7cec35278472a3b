"""Does a trained policy use what it sees, and where does the view get lost? (issue 14 diagnostics)

    python benchmarks/probe_policy.py CHECKPOINT... [--preset smoke/train-tiny-depth] --run RUN_DIR
        [--items 480] [--init]

Draws ``--items`` training states (seeded) from the training data of ``--preset`` (cached in
``RUN_DIR``, a finished or started ``panovln train --out RUN_DIR`` of that preset) and prints per
checkpoint (``--init``: a random-init network of the preset too):

* ``sensitivity``: the first action's KL divergence when one input (current image, depth, history,
  instruction) is swapped with another state's (``training/probe.py: input_sensitivity``);
* ``readout``: held-out R² of the depth around the agent (8 azimuth sectors) decoded linearly from the
  current image's fused tokens and from the hidden state that predicts the first action
  (``depth_readout``; needs a preset whose training items carry depth).

Numbers, never assertions.
"""

from __future__ import annotations

import argparse
import json
import random
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("checkpoints", nargs="*")
    ap.add_argument("--preset", default="smoke/train-tiny-depth")
    ap.add_argument("--run", required=True, help="the training run directory whose cached data to use")
    ap.add_argument("--items", type=int, default=480)
    ap.add_argument("--init", action="store_true", help="also probe a random-init network of the preset")
    a = ap.parse_args()

    import torch

    from panovln_cli.config import load_config
    from panovln_cli.policy.model import PanoVLNPolicy
    from panovln_cli.training.api import prepare_data
    from panovln_cli.training.collator import Collator
    from panovln_cli.training.distributed import DistInfo
    from panovln_cli.training.probe import depth_readout, input_sensitivity

    torch.set_num_threads(1)
    cfg = load_config(a.preset).config
    _, _, ds = prepare_data(cfg, Path(a.run), DistInfo())
    items = [ds[i] for i in random.Random(3).sample(range(len(ds)), min(a.items, len(ds)))]
    targets = (["init"] if a.init else []) + list(a.checkpoints)
    for ck in targets:
        if ck == "init":
            torch.manual_seed(cfg.policy.seed)
            pol = PanoVLNPolicy.from_config(cfg.policy.model_copy(update={"checkpoint": None}))
        else:
            pol = PanoVLNPolicy.from_pretrained(ck, runtime=cfg.policy)
        net = pol.network.eval()
        col = Collator(net.backbone, pol.cfg, geometry=net.uses_geometry)
        its = items if net.uses_geometry else [{k: v for k, v in it.items() if k != "depth"} for it in items]
        sens = input_sensitivity(net, col, its[:48])
        out = {"checkpoint": ck, "sensitivity": {k: round(v["kl"], 4) for k, v in sens.items()}}
        if items and items[0].get("depth") is not None:
            out["readout_r2"] = {k: round(v, 3) for k, v in depth_readout(net, col, items).items()}
        print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
