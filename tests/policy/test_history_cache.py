"""History feature cache: reuse across calls is bit-identical to recomputing."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from panovln_cli.config import load_config
from panovln_cli.policy.base import ListHistory, PolicyInput, make_policy
from panovln_cli.policy.history_cache import HistoryFeatureCache


@pytest.fixture(scope="module")
def policy():
    return make_policy("panovln", load_config("base/cpu").config)


def _episode(policy, frames, steps, cache: bool):
    policy.cache.enabled = cache
    policy.reset("ep-1")
    plans = []
    for s in steps:
        plans.append(policy.plan(PolicyInput("go through the door and stop", s, frames[s],
                                             ListHistory(frames[: s + 1]), episode_id="ep-1")))
    return plans, policy.cache.stats.as_dict()


def test_cache_on_off_identical_actions_and_logits(policy):
    rng = np.random.default_rng(1)
    frames = [rng.integers(0, 255, (120, 240, 3), dtype=np.uint8) for _ in range(130)]
    steps = [0, 4, 9, 15, 40, 100, 106, 112, 125]
    on, stats_on = _episode(policy, frames, steps, cache=True)
    off, stats_off = _episode(policy, frames, steps, cache=False)
    for a, b in zip(on, off):
        assert a.actions == b.actions
        assert np.array_equal(a.q, b.q)  # bit-identical, not just close
        assert a.info["scores"] == b.info["scores"]
        assert a.info["visual_tokens"] == b.info["visual_tokens"]
    assert stats_on["hits"] > 0 and stats_off["hits"] == 0
    assert stats_on["patches_encoded"] < stats_off["patches_encoded"]
    assert len(policy.cache) == 0  # cache disabled in the last run stores nothing


def test_cache_keys_prune_and_reset():
    from panovln_cli.policy.backbone import ImageFeatures

    c = HistoryFeatureCache()
    f = ImageFeatures(torch.zeros(4, 8), (1, 4, 4), 2)
    for i in range(5):
        c.put(c.key(i, (128, 64), "erp"), f)
    assert c.get(c.key(3, (128, 64), "erp")) is f and c.get(c.key(3, (448, 224), "erp")) is None
    assert c.prune(2) == 2 and len(c) == 3
    c.select("ep-2", 0)  # another episode / session: its own bucket
    assert c.get(c.key(3, (128, 64), "erp")) is None
    c.put(c.key(3, (128, 64), "erp"), f)
    c.select(None, 4)
    assert c.get(c.key(3, (128, 64), "erp")) is f and len(c) == 4
    c.reset("ep-2")
    assert len(c) == 3
    c.reset()
    assert len(c) == 0 and c.stats.hits == 0
    for i in range(6):  # least recently used buckets beyond max_episodes are dropped
        c.select(i, 0)
        c.put(c.key(0, (1, 1), "erp"), f)
    assert len(c) == c.max_episodes and "0" not in c.buckets and "5" in c.buckets
    off = HistoryFeatureCache(enabled=False)
    off.put(off.key(0, (1, 1), "erp"), f)
    assert len(off) == 0 and off.get(off.key(0, (1, 1), "erp")) is None


def test_new_episode_id_clears_cache(policy):
    rng = np.random.default_rng(2)
    frames = [rng.integers(0, 255, (120, 240, 3), dtype=np.uint8) for _ in range(20)]
    policy.cache.enabled = True
    policy.reset("a")
    policy.plan(PolicyInput("go", 10, frames[10], ListHistory(frames[:11]), episode_id="a"))
    assert len(policy.cache) == 10
    other = [f[::-1].copy() for f in frames]
    p_new = policy.plan(PolicyInput("go", 10, other[10], ListHistory(other[:11]), episode_id="b"))
    policy.cache.enabled = False
    policy.reset("b")
    p_ref = policy.plan(PolicyInput("go", 10, other[10], ListHistory(other[:11]), episode_id="b"))
    assert np.array_equal(p_new.q, p_ref.q)  # episode b never saw episode a's features


def test_episode_restart_without_reset_clears_cache(policy):
    rng = np.random.default_rng(4)
    a = [rng.integers(0, 255, (120, 240, 3), dtype=np.uint8) for _ in range(12)]
    b = [f[:, ::-1].copy() for f in a]
    policy.cache.enabled = True
    policy.reset()
    policy.plan(PolicyInput("go", 11, a[11], ListHistory(a), episode_id=""))
    policy.plan(PolicyInput("go", 0, b[0], ListHistory(b[:1]), episode_id=""))  # index went back: new episode
    got = policy.plan(PolicyInput("go", 11, b[11], ListHistory(b), episode_id=""))
    policy.cache.enabled = False
    policy.reset()
    ref = policy.plan(PolicyInput("go", 11, b[11], ListHistory(b), episode_id=""))
    assert np.array_equal(got.q, ref.q)


def test_replayed_lookups_match_the_policy_cache(policy):
    """``replay_history_lookups`` counts exactly the history hits/misses the policy's calls make."""
    from functools import partial

    from panovln_cli.policy.history_cache import replay_history_lookups
    from panovln_cli.policy.inputs import history_indices

    cfg = policy.cfg
    rng = np.random.default_rng(5)
    frames = [rng.integers(0, 255, (60, 120, 3), dtype=np.uint8) for _ in range(50)]
    steps = list(range(0, 50, 4))
    _, stats = _episode(policy, frames, steps, cache=True)
    rule = partial(history_indices, max_frames=cfg.history_max_frames, window=cfg.history_window,
                   mode=cfg.history_sampling)
    rep = replay_history_lookups(rule, steps, cfg.history_window)
    assert stats["hits"] == rep.hits > 0
    assert stats["misses"] == rep.misses + len(steps)  # the policy also encodes each current frame


def test_grid_history_keeps_reusing_frames_over_a_500_step_episode():
    """Exactly 10 frames per call (issue 16 item 15) without losing the cache's reuse: history hit
    rate over a 500-step episode with a call every 4 steps (measured 0.927; linspace 0.610)."""
    from functools import partial

    from panovln_cli.config.sections.policy import HISTORY_MAX_FRAMES, HISTORY_WINDOW
    from panovln_cli.policy.history_cache import replay_history_lookups
    from panovln_cli.policy.inputs import history_indices

    steps = list(range(0, 500, 4))
    rates = {}
    for mode in ("grid", "linspace"):
        rule = partial(history_indices, max_frames=HISTORY_MAX_FRAMES, window=HISTORY_WINDOW, mode=mode)
        st = replay_history_lookups(rule, steps, HISTORY_WINDOW)
        assert st.hits + st.misses == sum(len(rule(c)) for c in steps)
        rates[mode] = st.hits / (st.hits + st.misses)
    assert rates["grid"] >= 0.9 and rates["linspace"] < 0.7
