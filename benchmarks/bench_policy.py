"""Per-call latency and vision FLOPs of the tiny PanoVLN policy on CPU, history cache on vs off.

One simulated episode (random ERPs at the CPU preset's render size; calls every ``--stride``
steps, as CGE executes 4–18 actions per call) is planned twice in the same process, with the
history feature cache on and off. Reported for the calls that see the full 10 history frames:
latency (mean / median), vision-encoder FLOPs per call — analytic (patch embedding, QKV/proj,
attention, MLP, merger) over the images each call actually encoded, and as counted by
``torch.utils.flop_counter.FlopCounterMode`` around the vision tower (which sees the matmuls and
the convolution but not CPU flash-attention kernels, so it is lower by exactly the attention
term) — and patches encoded; plus the same schedule's vision FLOPs for the full-size Qwen3.5-4B
vision tower at the paper's sizes.

    python benchmarks/bench_policy.py [--preset base/cpu] [--steps 240] [--stride 6] [--json OUT]

Target (issue 5): >= 3x fewer vision FLOPs per call with the cache.

``--overhead`` (issue 15) instead measures one call end to end against its bare arithmetic, in the same
run and on the same inputs: each call of the schedule is replayed as just the model — the vision
tower on the images the call encoded, the prefill forward and the H − 1 cached decoding forwards of
the chosen words (ready tensors, no input preparation, no scoring) — and the medians of call
latency, bare time and their ratio are printed (target: call ≤ 3× bare), also per episode for a
batched call of ``--batch`` episodes.

    python benchmarks/bench_policy.py --overhead [--checkpoint checkpoints/tiny-synthetic] [--batch 8]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


def vision_flops(vcfg, grid_thw) -> int:
    """FLOPs of one Qwen3.5-style vision-tower call on one image (matmuls, conv, attention)."""
    t, h, w = grid_thw
    n = t * h * w
    d, inter, m = vcfg.hidden_size, vcfg.intermediate_size, vcfg.spatial_merge_size
    patch_in = vcfg.in_channels * vcfg.temporal_patch_size * vcfg.patch_size ** 2
    flops = 2 * n * patch_in * d  # patch embedding (Conv3d)
    per_block = 2 * n * d * 3 * d + 2 * n * d * d + 2 * 2 * n * n * d + 2 * 2 * n * d * inter
    flops += vcfg.depth * per_block
    merged, dm = n // (m * m), d * m * m
    flops += 2 * merged * dm * dm + 2 * merged * dm * vcfg.out_hidden_size
    return int(flops)


class VisionMeter:
    """Wraps ``network.encode_each`` to count vision FLOPs with torch's FLOP counter."""

    def __init__(self, network, count: bool):
        from torch.utils.flop_counter import FlopCounterMode

        self.network, self.count, self.flops, self.grids = network, count, 0, []
        self._orig = network.encode_each
        self._mode_cls = FlopCounterMode

        def wrapped(images):
            self.grids += [img.grid_thw for img in images]
            if not self.count:
                return self._orig(images)
            with self._mode_cls(display=False) as fc:
                out = self._orig(images)
            self.flops += fc.get_total_flops()
            return out

        network.encode_each = wrapped

    def take(self) -> tuple[int, list]:
        f, g = self.flops, self.grids
        self.flops, self.grids = 0, []
        return f, g


def run_episode(policy, frames, steps, instruction, meter) -> list[dict]:
    from panovln_cli.policy.base import ListHistory, PolicyInput

    policy.reset("bench")
    out = []
    for s in steps:
        inp = PolicyInput(instruction, s, frames[s], ListHistory(frames[: s + 1]), episode_id="bench")
        t0 = time.perf_counter()
        plan = policy.plan(inp)
        dt = time.perf_counter() - t0
        flops, grids = meter.take()
        out.append({"step": s, "latency_s": dt, "flops": flops, "grids": grids, "plan": plan,
                    "n_hist": len(plan.info["history_frames"])})
    return out


class CallRecorder:
    """Keeps what each policy call fed the model (images encoded, prefills, decoded actions)."""

    def __init__(self, policy):
        from panovln_cli.policy import decoding

        self.policy, self.images, self.prefills, self.results, self.prefixes = policy, [], [], [], []
        self._enc, self._dec, self._mod = policy.network.encode_each, decoding.greedy_decode_batch, decoding

        def enc(images):
            self.images.append(list(images))
            return self._enc(images)

        def dec(model, prefills, vocab, horizon, pad_token_id=0, prefixes=None, **kw):
            res = self._dec(model, prefills, vocab, horizon, pad_token_id, prefixes, **kw)
            self.prefills.append(list(prefills))
            self.prefixes.append(list(prefixes) if prefixes else [None] * len(prefills))
            self.results.append(res)
            return res

        policy.network.encode_each = enc
        decoding.greedy_decode_batch = dec

    def take(self):
        out = (self.images, self.prefills, self.results, self.prefixes)
        self.images, self.prefills, self.results, self.prefixes = [], [], [], []
        return out

    def close(self):
        self.policy.network.encode_each = self._enc
        self._mod.greedy_decode_batch = self._dec


def bare_seconds(policy, encode, images, prefill, actions, prefix=None) -> float:
    """The model's own work of one call: vision tower, prefill, H − 1 cached single-word forwards.
    With the call's cached text ``prefix`` (``policy.prefix_cache``) the prefill is the rest of the
    prompt on top of it, as in the call."""
    import torch

    from panovln_cli.policy.decoding import cache_kwarg, output_cache
    from panovln_cli.policy.prefix_cache import prefill_with_prefixes

    vlm, vocab = policy.network.vlm, policy.vocab
    kw = cache_kwarg(vlm)
    steps = [torch.tensor([vocab.word_ids(a, i)], dtype=torch.long) for i, a in enumerate(actions[:-1])]
    with torch.inference_mode():
        t0 = time.perf_counter()
        for imgs in images:
            encode(imgs)
        if prefix is not None:
            out, _, _ = prefill_with_prefixes(vlm, [prefill], [prefix], 0, kw)
            pos = prefill["position_ids"].amax().view(1, 1, 1) + 1
        else:
            out = vlm(**prefill, use_cache=True, logits_to_keep=1)
            pos = prefill["input_ids"].shape[1] + vlm.model.rope_deltas.view(1, 1, 1)
        cache = output_cache(out)
        for i, ids in enumerate(steps):
            out = vlm(input_ids=ids, use_cache=True, logits_to_keep=1, position_ids=(pos + i).expand(3, 1, 1),
                      **{kw: cache})
            cache = output_cache(out)
        return time.perf_counter() - t0


def overhead(args) -> None:
    """Call latency vs bare forward + decode arithmetic (medians), single calls and batched calls."""
    from panovln_cli.config import load_config
    from panovln_cli.policy.base import ListHistory, PolicyInput
    from panovln_cli.policy.model import PanoVLNPolicy, torch_threads

    cfg = load_config(args.preset).config
    policy = PanoVLNPolicy.from_pretrained(args.checkpoint) if args.checkpoint else \
        PanoVLNPolicy.from_config(cfg)
    h = cfg.sim.erp_height
    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 255, (h, 2 * h, 3), dtype=np.uint8) for _ in range(args.steps)]
    steps = list(range(0, args.steps, args.stride))
    instr = "Walk past the sofa, go through the door on the left and stop at the kitchen counter."
    rec = CallRecorder(policy)
    calls, bares, ratios = [], [], []
    try:
        policy.reset("bench")
        for n, s in enumerate(steps):
            inp = PolicyInput(instr, s, frames[s], ListHistory(frames[: s + 1]), episode_id="bench")
            t0 = time.perf_counter()
            plan = policy.plan(inp)
            call = time.perf_counter() - t0
            images, prefills, _, prefixes = rec.take()
            with torch_threads(policy.cpu_threads):
                bare = min(bare_seconds(policy, rec._enc, images, prefills[0][0], plan.actions, prefixes[0][0])
                           for _ in range(2))
            if n >= 3:  # warm-up calls left out
                calls.append(call)
                bares.append(bare)
                ratios.append(call / bare)
        k = max(1, int(args.batch))
        per_ep = []
        for e in range(k):
            policy.reset(f"b{e}")
        for s in steps[3:]:
            inps = [PolicyInput(instr + " " * e, s, frames[(s + 7 * e) % len(frames)],
                                ListHistory(frames[: s + 1]), episode_id=f"b{e}") for e in range(k)]
            t0 = time.perf_counter()
            policy.plan_batch(inps)
            per_ep.append((time.perf_counter() - t0) / k)
            rec.take()
    finally:
        rec.close()
    med = statistics.median
    print(f"tiny policy call vs its bare arithmetic ({args.checkpoint or args.preset}), {len(calls)} calls, "
          f"torch threads {policy.cpu_threads}")
    print(f"  call latency   median {med(calls) * 1e3:7.1f} ms")
    print(f"  bare (vision + prefill + {policy.horizon - 1} decode forwards) median {med(bares) * 1e3:7.1f} ms")
    print(f"  ratio call / bare  median {med(ratios):.2f}x  (target <= 3x)")
    print(f"  batched call of {k} episodes: median {med(per_ep) * 1e3:7.1f} ms per episode "
          f"({med(calls) / med(per_ep):.2f}x fewer ms per episode than single calls; "
          f"{med(per_ep) / med(bares):.2f}x the single call's bare time)")
    print(f"  load average {os.getloadavg()[0]:.1f} (shared CPU: timings are noisy; medians)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="base/cpu")
    ap.add_argument("--steps", type=int, default=240, help="episode length (frames)")
    ap.add_argument("--stride", type=int, default=6, help="actions executed per call")
    ap.add_argument("--json", default=None, help="write the figures to this JSON file")
    ap.add_argument("--overhead", action="store_true", help="call latency vs bare arithmetic (issue 15)")
    ap.add_argument("--checkpoint", default=None, help="--overhead: a checkpoint (default: the preset's tiny model)")
    ap.add_argument("--batch", type=int, default=8, help="--overhead: episodes per batched call")
    args = ap.parse_args()
    if args.overhead:
        overhead(args)
        return

    from memory_estimate import QWEN3_5_4B_VISION

    from panovln_cli.config import load_config
    from panovln_cli.config.sections.policy import PolicyConfig
    from panovln_cli.policy.backbone import build_tiny_backbone
    from panovln_cli.policy.base import make_policy
    from panovln_cli.policy.inputs import build_call_inputs, history_indices

    cfg = load_config(args.preset).config
    t0 = time.perf_counter()
    policy = make_policy("panovln", cfg)
    build_s = time.perf_counter() - t0
    h = cfg.sim.erp_height
    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 255, (h, 2 * h, 3), dtype=np.uint8) for _ in range(args.steps)]
    steps = list(range(0, args.steps, args.stride))
    instr = "Walk past the sofa, go through the door on the left and stop at the kitchen counter."
    vcfg = policy.network.backbone.config.vision_config

    results = {}
    for cache in (True, False):  # same process, same frames, same calls
        policy.cache.enabled = cache
        meter = VisionMeter(policy.network, count=False)
        run_episode(policy, frames, steps[:3], instr, meter)  # warm-up
        lat = run_episode(policy, frames, steps, instr, meter)
        meter.count = True
        fl = run_episode(policy, frames, steps, instr, meter)  # FLOP-counted pass (slower; not timed)
        policy.network.encode_each = meter._orig
        full = [r for r in lat if r["n_hist"] == cfg.policy.history_max_frames]
        full_fl = [r for r in fl if r["n_hist"] == cfg.policy.history_max_frames]
        results["on" if cache else "off"] = {
            "calls": len(lat), "calls_full_history": len(full),
            "latency_mean_s": statistics.mean(r["latency_s"] for r in full),
            "latency_median_s": statistics.median(r["latency_s"] for r in full),
            "latency_mean_all_s": statistics.mean(r["latency_s"] for r in lat),
            "vision_flops_per_call": statistics.mean(r["flops"] for r in full_fl),
            "vision_flops_per_call_all": statistics.mean(r["flops"] for r in fl),
            "analytic_tiny_flops_per_call": statistics.mean(sum(vision_flops(vcfg, g) for g in r["grids"])
                                                            for r in full_fl),
            "patches_per_call": statistics.mean(sum(g[0] * g[1] * g[2] for g in r["grids"]) for r in full_fl),
            "visual_tokens": full[-1]["plan"].info["visual_tokens"],
            "actions": [r["plan"].actions for r in lat],
            "q": [r["plan"].q.tolist() for r in lat],
            "schedule_grids": [r["grids"] for r in fl],
        }
    on, off = results["on"], results["off"]
    identical = on["actions"] == off["actions"] and on["q"] == off["q"]

    # the same call schedule at paper scale: which frames each call encodes, full-size vision tower
    from types import SimpleNamespace

    pcfg = PolicyConfig()
    big = SimpleNamespace(in_channels=3, **QWEN3_5_4B_VISION)
    bb = build_tiny_backbone("qwen3_5", min_pixels=pcfg.image_min_pixels)
    erp = np.zeros((960, 1920, 3), np.uint8)
    call = build_call_inputs(bb, pcfg, instr, erp, [erp], [0])
    g_hist, g_cur = call.images[0].grid_thw, call.images[1].grid_thw
    f_cur, f_hist = vision_flops(big, g_cur), vision_flops(big, g_hist)
    seen: set[int] = set()
    paper = {"on": [], "off": []}
    for s in steps:
        idx = history_indices(s, pcfg.history_max_frames, pcfg.history_window, pcfg.history_sampling)
        if len(idx) < pcfg.history_max_frames:
            seen |= set(idx)
            continue
        new = [i for i in idx if i not in seen]
        seen |= set(idx)
        paper["off"].append(f_cur + len(idx) * f_hist)
        paper["on"].append(f_cur + len(new) * f_hist)
    paper_ratio = statistics.mean(paper["off"]) / statistics.mean(paper["on"])

    out = {
        "preset": args.preset, "build_s": build_s, "stride": args.stride, "steps": args.steps,
        "cache_on": {k: v for k, v in on.items() if k not in ("actions", "q", "schedule_grids")},
        "cache_off": {k: v for k, v in off.items() if k not in ("actions", "q", "schedule_grids")},
        "vision_flops_ratio": off["analytic_tiny_flops_per_call"] / on["analytic_tiny_flops_per_call"],
        "vision_flops_ratio_counter": off["vision_flops_per_call"] / on["vision_flops_per_call"],
        "latency_ratio": off["latency_mean_s"] / on["latency_mean_s"],
        "identical_plans": identical,
        "paper_scale": {"current_grid": g_cur, "history_grid": g_hist, "current_gflops": f_cur / 1e9,
                        "history_gflops": f_hist / 1e9, "gflops_per_call_off": statistics.mean(paper["off"]) / 1e9,
                        "gflops_per_call_on": statistics.mean(paper["on"]) / 1e9, "ratio": paper_ratio},
        "load_average": os.getloadavg(),
    }
    print(f"tiny PanoVLN policy on CPU ({args.preset}), {len(steps)} calls every {args.stride} steps; "
          f"figures over the {on['calls_full_history']} calls with 10 history frames")
    print(f"  visual tokens per call   {on['visual_tokens']}")
    for name, r in (("cache on ", on), ("cache off", off)):
        print(f"  {name}: latency mean {r['latency_mean_s'] * 1e3:7.1f} ms  median {r['latency_median_s'] * 1e3:7.1f} ms"
              f" | vision {r['analytic_tiny_flops_per_call'] / 1e6:6.2f} MFLOP/call"
              f" (counter w/o attention {r['vision_flops_per_call'] / 1e6:.2f})"
              f" | {r['patches_per_call']:.0f} patches/call")
    print(f"  vision FLOPs ratio off/on {out['vision_flops_ratio']:.2f}x (counter {out['vision_flops_ratio_counter']:.2f}x)"
          f"   latency ratio {out['latency_ratio']:.2f}x"
          f"   identical actions and q: {identical}")
    ps = out["paper_scale"]
    print(f"  paper scale (Qwen3.5-4B vision, 960x384 + 10 x 448x160): {ps['gflops_per_call_off']:.0f} GFLOP/call off, "
          f"{ps['gflops_per_call_on']:.0f} on -> {ps['ratio']:.2f}x")
    print(f"  load average {out['load_average'][0]:.1f} (shared CPU: latencies are upper bounds)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
