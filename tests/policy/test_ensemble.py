"""``policy.ensemble``: other checkpoints decoded in lockstep, the plan following the mean of their q."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from panovln_cli.actions import ACTIONS, normalise_over_actions  # noqa: E402
from panovln_cli.config import load_config  # noqa: E402
from panovln_cli.errors import ConfigError  # noqa: E402
from panovln_cli.policy.base import ListHistory, PolicyInput  # noqa: E402
from panovln_cli.policy.decode_step import mixture_scores  # noqa: E402
from panovln_cli.policy.model import PanoVLNPolicy, torch_threads  # noqa: E402

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _cfg(*extra):
    return load_config("base/cpu", list(extra)).config.policy


def _inputs(n=3, step=2):
    rng = np.random.default_rng(0)
    out = []
    for k in range(n):
        frames = [rng.integers(0, 255, (120, 240, 3), dtype=np.uint8) for _ in range(step + 1)]
        out.append(PolicyInput("go to the kitchen" + " then stop" * k, step, frames[-1], ListHistory(frames),
                               episode_id=f"e{k}"))
    return out


@pytest.fixture(scope="module")
def members(tmp_path_factory):
    """Two tiny random navigators of the same architecture from different seeds, saved as checkpoints."""
    root = tmp_path_factory.mktemp("ensemble")
    out = []
    for seed in (5, 6):
        pol = PanoVLNPolicy.from_config(_cfg(f"policy.seed={seed}"))
        pol.save_pretrained(str(root / f"s{seed}"))
        out.append(str(root / f"s{seed}"))
    return out


def test_mixture_scores_is_the_log_of_the_mean_q_and_one_network_is_left_alone():
    a = torch.log(torch.tensor([[0.7, 0.1, 0.1, 0.1]]))
    b = torch.log(torch.tensor([[0.1, 0.5, 0.3, 0.1]])) + 3.0  # unnormalised word scores: q is a softmax
    mixed = mixture_scores([a, b])
    assert torch.allclose(torch.exp(mixed), torch.tensor([[0.4, 0.3, 0.2, 0.1]]), atol=1e-6)
    assert mixture_scores([b]) is b


def test_an_ensemble_of_a_network_with_itself_plans_as_the_network(members):
    with torch_threads(1):
        alone = PanoVLNPolicy.from_pretrained(members[0], runtime=_cfg())
        twice = PanoVLNPolicy.from_pretrained(members[0], runtime=_cfg(f"policy.ensemble=[{members[0]}]"))
        assert len(twice.members) == 1
        for step in (2, 8):  # a second call: the members' history caches carry on per episode
            a, b = alone.plan_batch(_inputs(step=step)), twice.plan_batch(_inputs(step=step))
            assert [p.actions for p in a] == [p.actions for p in b]
            assert all(np.allclose(x.q, y.q, atol=1e-5) for x, y in zip(a, b))


def test_the_plan_follows_the_mean_q_of_the_members(members):
    """Each member teacher-forced along the ensemble's words gives q per position; their mean is the plan's
    q, and each word is its argmax."""
    with torch_threads(1):
        ens = PanoVLNPolicy.from_pretrained(members[0], runtime=_cfg(f"policy.ensemble=[{members[1]}]"))
        plans = ens.plan_batch(_inputs())
        solo = [PanoVLNPolicy.from_pretrained(m, runtime=_cfg()) for m in members]
        forced = []
        for pol in solo:
            scores = _forced_scores(pol, _inputs(), [p.actions for p in plans])
            forced.append([normalise_over_actions(s) for s in scores])
    for k, plan in enumerate(plans):
        mean_q = (forced[0][k] + forced[1][k]) / 2
        np.testing.assert_allclose(plan.q, mean_q, atol=1e-5)
        assert [ACTIONS[i] for i in mean_q.argmax(axis=1)] == plan.actions
    assert any(not np.allclose(forced[0][k], forced[1][k], atol=1e-3) for k in range(len(plans)))  # they differ


def _forced_scores(pol, inputs, actions):
    """Word scores of ``pol`` along given action sequences: its decoding, fed those words instead of its own."""
    from panovln_cli.policy import decode_step

    words = iter([torch.tensor([[pol.vocab.word_ids(a[i], i)[0]] for a in actions]) for i in range(len(actions[0]))])
    orig = decode_step.DecodeStream.feed
    decode_step.DecodeStream.feed = lambda self, nxt, i: orig(self, next(words), i)
    try:
        plans = pol.plan_batch(inputs)
    finally:
        decode_step.DecodeStream.feed = orig
    return [np.asarray(p.info["scores"]) for p in plans]


def test_a_member_with_another_horizon_is_refused(tmp_path, members):
    other = PanoVLNPolicy.from_config(_cfg("policy.horizon=6"))
    other.save_pretrained(str(tmp_path / "h6"))
    with pytest.raises(ConfigError, match="H = 6") as ei:
        PanoVLNPolicy.from_pretrained(members[0], runtime=_cfg(f"policy.ensemble=[{tmp_path / 'h6'}]"))
    assert ei.value.where == "policy.ensemble[0]"


def test_lockstep_decoding_needs_single_token_action_words(members, monkeypatch):
    from panovln_cli.policy.decoding import ActionVocabulary

    words = tuple((300 + 2 * i, 301 + 2 * i) for i in range(4))  # two tokens per word
    monkeypatch.setattr(ActionVocabulary, "from_tokenizer", classmethod(lambda cls, tok: cls(words, words)))
    with pytest.raises(ConfigError, match="one token each") as ei:
        PanoVLNPolicy.from_pretrained(members[0], runtime=_cfg("policy.mirror_tta=true"))
    assert ei.value.where == "policy.mirror_tta"
