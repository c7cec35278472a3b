"""Does the navigator handle the mirror image of its world? The diagnostic behind ``policy.mirror_tta``.

    python benchmarks/probe_mirror.py OUT [--split val_dev] [--checkpoint CK] [--set KEY=VALUE ...]

Evaluates a checkpoint (default: the shipped navigator with its stop verifier, as ``panovln eval``
runs it) where every call sees only the mirror image of its input — panoramas, history and range
flipped about the heading, ``left``/``right`` swapped in the instruction — and the mirrored plan is
executed with ``left`` and ``right`` swapped back (:func:`panovln_cli.policy.mirror.mirror_input`). The
episodes, starts and goals are unchanged, so the run pairs with the plain one (``panovln metrics RUN
OUT --paired``). A policy that learnt navigation without a handedness bias scores the same; a drop
says the mirrored calls are out of its distribution, and so is the averaged ``mirror_tta`` plan.
One worker process (the wrapper is registered in this process only).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _register() -> None:
    import numpy as np

    from panovln_cli.actions import ACTIONS
    from panovln_cli.policy.base import Plan, register_policy
    from panovln_cli.policy.mirror import MIRROR_ACTIONS, mirror_input
    from panovln_cli.policy.model import PanoVLNPolicy

    class MirroredOnly(PanoVLNPolicy):
        """The PanoVLN policy planning on the mirror image of every call, its plan mirrored back."""

        def plan_batch(self, inputs):
            plans = super().plan_batch([mirror_input(i) for i in inputs])
            perm = list(MIRROR_ACTIONS)
            return [Plan([ACTIONS[MIRROR_ACTIONS[ACTIONS.index(a)]] for a in p.actions], np.asarray(p.q)[:, perm],
                         latency_s=p.latency_s, info=p.info) for p in plans]

        def plan(self, inp):
            return self.plan_batch([inp])[0]

    register_policy("panovln-mirrored", MirroredOnly.from_config)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", type=Path)
    ap.add_argument("--split", default="val_dev")
    ap.add_argument("--checkpoint", default=None, help="default: the shipped navigator and its stop verifier")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    from panovln_cli.cli.main import quiet_third_party

    quiet_third_party()  # no transformers "Loading weights" bars in the output
    from panovln_cli.config import load_config
    from panovln_cli.evaluation.evaluate import evaluate
    from panovln_cli.policy.shipped import SHIPPED_VERIFIER_THRESHOLD, shipped_checkpoint, shipped_verifier

    _register()
    ck = args.checkpoint or shipped_checkpoint()
    sets = ["policy.name=panovln-mirrored", f"policy.checkpoint={ck}", f"bench.split={args.split}",
            "cge.strategy=cge", "eval.workers=1"]
    if args.checkpoint is None and shipped_verifier() is not None:
        sets += [f"policy.stop_verifier={shipped_verifier()}",
                 f"policy.stop_verifier_threshold={SHIPPED_VERIFIER_THRESHOLD}"]
    res = evaluate(load_config("base/cpu", sets + args.set), args.out)
    s = res.summary
    print(f"mirrored calls only, {args.split}, {ck}: SR {s.SR:.1f} SPL {s.SPL:.1f} OS {s.OS:.1f} -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
