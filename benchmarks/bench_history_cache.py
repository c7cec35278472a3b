"""History-cache hit rate of the history sampling rules (prints figures; never asserts).

One simulated episode of ``--steps`` observations with a policy call every ``--every`` steps
(E = 4: the CGE minimum execution), history looked up in the policy's real
:class:`HistoryFeatureCache` the way ``PanoVLNPolicy`` does (``replay_history_lookups``). For each
rule: history hit rate over the whole episode and over the calls at steps 11-100 (window still
filling), and the frames per call there (Appendix A: up to 10 from the latest 100).

    python benchmarks/bench_history_cache.py [--steps 500] [--every 4] [--frames 10] [--window 100]

Rules: ``grid-before`` is the grid rule before issue 16 item 15 (stride ``ceil(n/M)``: 6-9 frames
at many calls while the window fills), kept here only for comparison; ``grid`` and ``linspace``
are ``policy.history_sampling``.
"""

from __future__ import annotations

import argparse
import math
from functools import partial

from panovln_cli.config.sections.policy import HISTORY_MAX_FRAMES, HISTORY_WINDOW
from panovln_cli.policy.history_cache import replay_history_lookups
from panovln_cli.policy.inputs import history_indices


def grid_before(step: int, max_frames: int, window: int) -> list[int]:
    """The previous grid rule (stride ceil(n/M) on the absolute grid, latest M points)."""
    if step <= 0 or max_frames <= 0:
        return []
    lo = max(0, step - window)
    n = step - lo
    if n <= max_frames:
        return list(range(lo, step))
    s = math.ceil(n / max_frames)
    return list(range(math.ceil(lo / s) * s, step, s))[-max_frames:]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--every", type=int, default=4)
    ap.add_argument("--frames", type=int, default=HISTORY_MAX_FRAMES)
    ap.add_argument("--window", type=int, default=HISTORY_WINDOW)
    a = ap.parse_args()
    rules = {"grid-before": partial(grid_before, max_frames=a.frames, window=a.window),
             "grid": partial(history_indices, max_frames=a.frames, window=a.window, mode="grid"),
             "linspace": partial(history_indices, max_frames=a.frames, window=a.window, mode="linspace")}
    calls = list(range(0, a.steps, a.every))
    filling = [c for c in calls if 11 <= c <= 100]
    print(f"episode of {a.steps} steps, a call every {a.every} ({len(calls)} calls), "
          f"M = {a.frames} from the latest {a.window}")
    print(f"{'rule':<12} {'hit rate':>9} {'hits/lookups':>13} {'hit 11-100':>11} "
          f"{'frames 11-100 (min/mean)':>25} {'calls < M':>10}")
    for name, rule in rules.items():
        st = replay_history_lookups(rule, calls, a.window)
        early = replay_history_lookups(rule, [c for c in calls if c <= 100], a.window)
        base = replay_history_lookups(rule, [c for c in calls if c < 11], a.window)
        eh, em = early.hits - base.hits, early.misses - base.misses
        counts = [len(rule(c)) for c in filling]
        short = sum(n < min(a.frames, c) for n, c in zip(counts, filling)) / max(1, len(filling))
        total = st.hits + st.misses
        print(f"{name:<12} {st.hits / max(1, total):>9.3f} {st.hits:>6}/{total:<6} "
              f"{eh / max(1, eh + em):>11.3f} {min(counts):>12}/{sum(counts) / len(counts):<12.2f} "
              f"{short:>10.0%}")


if __name__ == "__main__":
    main()
