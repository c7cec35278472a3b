"""``policy.stop_verifier``: a goal-room head of a second checkpoint vetoes the navigator's stops."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from panovln_cli.config import load_config
from panovln_cli.errors import ConfigError
from panovln_cli.policy.base import ListHistory, PolicyInput
from panovln_cli.policy.decoding import gate_stop, greedy_decode_batch
from panovln_cli.policy.model import PanoVLNPolicy, checkpoint_policy_config, torch_threads
from panovln_cli.policy.stop_verifier import NO_STOP, verified_min_stop_q
from policy_helpers import goal_room_verifier, stop_loving

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _cfg(*extra):
    return load_config("base/cpu", list(extra)).config.policy


def _inputs(n=2):
    rng = np.random.default_rng(0)
    out = []
    for k in range(n):
        frames = [rng.integers(0, 255, (120, 240, 3), dtype=np.uint8) for _ in range(3)]
        out.append(PolicyInput("go to the kitchen" + " then stop" * k, 2, frames[-1], ListHistory(frames),
                               episode_id=f"e{k}"))
    return out


@pytest.fixture(scope="module")
def verifiers(tmp_path_factory):
    """Two verifier checkpoints whose goal-room head says 'in the goal room' with p ≈ 0 and ≈ 1."""
    root = tmp_path_factory.mktemp("verifiers")
    out = {}
    for name, bias in (("never", -30.0), ("always", 30.0)):
        torch.manual_seed(1)
        pol = goal_room_verifier(PanoVLNPolicy.from_config(_cfg("policy.goal_room_head=true")), bias)
        pol.save_pretrained(str(root / name))
        out[name] = str(root / name)
    return out


def test_gate_stop_takes_one_threshold_per_row():
    scores = torch.log(torch.tensor([[0.7, 0.1, 0.1, 0.1], [0.7, 0.2, 0.05, 0.05], [0.1, 0.8, 0.05, 0.05]]))
    choice = scores.argmax(dim=1)
    assert gate_stop(scores, choice, [NO_STOP, 0.0, NO_STOP]).tolist() == [1, 0, 1]
    assert gate_stop(scores, choice, [0.0, 0.0, 0.0]).tolist() == [0, 0, 1]
    assert gate_stop(scores, choice, 0.8).tolist() == [1, 1, 1]
    assert verified_min_stop_q(0.3, [0.2, 0.5, 0.9], 0.5) == [NO_STOP, 0.3, 0.3]


def test_decode_rejects_a_threshold_list_of_the_wrong_length():
    with pytest.raises(ValueError, match="2 values for 1 prompts"):
        greedy_decode_batch(None, [{}], None, 4, min_stop_q=[0.0, 0.0])


def test_a_verifier_that_sees_no_goal_room_removes_every_stop(verifiers):
    with torch_threads(1):
        plain = stop_loving(PanoVLNPolicy.from_config(_cfg()))
        vetoed = stop_loving(PanoVLNPolicy.from_config(_cfg(f"policy.stop_verifier={verifiers['never']}")))
        allowed = stop_loving(PanoVLNPolicy.from_config(_cfg(f"policy.stop_verifier={verifiers['always']}")))
        base = plain.plan_batch(_inputs())
        never = vetoed.plan_batch(_inputs())
        always = allowed.plan_batch(_inputs())
    assert all(set(p.actions) == {"stop"} for p in base)  # the navigator alone stops at once
    assert all("stop" not in p.actions for p in never)  # the best other word instead
    assert all(p.info["goal_room_p"] < 1e-6 for p in never)
    assert [p.actions for p in always] == [p.actions for p in base]
    assert all(np.allclose(a.q, b.q, atol=1e-6) for a, b in zip(always, base))
    assert all(p.info["goal_room_p"] > 1 - 1e-6 for p in always)


def test_probabilities_are_the_heads_on_the_last_prompt_position(verifiers):
    with torch_threads(1):
        pol = PanoVLNPolicy.from_pretrained(verifiers["never"], runtime=_cfg())
        with torch.no_grad():
            pol.network.goal_room_head.weight.normal_()
            pol.network.goal_room_head.bias.zero_()
        batch = pol.goal_room_probabilities(_inputs())
        one = [pol.goal_room_probabilities([inp])[0] for inp in _inputs()]
    assert np.allclose(batch, one, atol=1e-6) and all(0 < p < 1 for p in batch) and batch[0] != batch[1]


def test_a_verifier_without_a_head_and_the_run_time_override(tmp_path, verifiers):
    torch.manual_seed(0)
    PanoVLNPolicy.from_config(_cfg()).save_pretrained(str(tmp_path / "plain"))
    with pytest.raises(ConfigError) as e:
        PanoVLNPolicy.from_config(_cfg(f"policy.stop_verifier={tmp_path / 'plain'}"))
    assert e.value.where == "policy.stop_verifier" and "goal_room_head=true" in e.value.fix
    got = checkpoint_policy_config(str(tmp_path / "plain"), runtime=_cfg(
        f"policy.stop_verifier={verifiers['never']}", "policy.stop_verifier_threshold=0.7"))
    assert got.stop_verifier == verifiers["never"] and got.stop_verifier_threshold == 0.7
    assert got.stop_verifier_confirm is None
    got = checkpoint_policy_config(str(tmp_path / "plain"), runtime=_cfg(
        f"policy.stop_verifier={verifiers['never']}", "policy.stop_verifier_confirm=0.95",
        "policy.stop_verifier_confirm_q=0.3"))
    assert got.stop_verifier_confirm == 0.95 and got.stop_verifier_confirm_q == 0.3
    assert checkpoint_policy_config(str(tmp_path / "plain"), runtime=_cfg()).stop_verifier is None


def test_confirm_stop_asks_for_a_stop_per_row_where_its_q_is_high_enough():
    from panovln_cli.policy.stop_rules import confirm_stop
    from panovln_cli.policy.stop_verifier import confirmed_first_stop_q

    # ACTIONS order: stop, forward, left, right; q(stop) = 0.05, 0.3, 0.6
    scores = torch.log(torch.tensor([[0.05, 0.85, 0.05, 0.05], [0.3, 0.5, 0.1, 0.1], [0.6, 0.2, 0.1, 0.1]]))
    choice = scores.argmax(dim=1)
    assert confirm_stop(scores, choice, None).tolist() == [1, 1, 0]
    assert confirm_stop(scores, choice, [0.2, 0.2, 0.2]).tolist() == [1, 0, 0]
    assert confirm_stop(scores, choice, [0.01, NO_STOP, 0.2]).tolist() == [0, 1, 0]
    assert confirm_stop(scores, choice, [NO_STOP] * 3).tolist() == [1, 1, 0]
    assert confirmed_first_stop_q([0.5, 0.95, 0.99], 0.95, 0.2) == [NO_STOP, 0.2, 0.2]
    assert confirmed_first_stop_q([0.5, 0.95], None, 0.2) is None


def test_a_confident_verifier_with_confirm_stops_a_navigator_that_would_walk_on(verifiers):
    """The random-init navigator does not choose stop first; with confirm on and a verifier that is sure it
    stands in the goal room, its first action becomes stop; with a verifier that is sure it does not,
    nothing changes. Every plan records the navigator's own q(stop) at the first position."""
    with torch_threads(1):
        plain = PanoVLNPolicy.from_config(_cfg())
        base = plain.plan_batch(_inputs())
        assert all(p.actions[0] != "stop" for p in base)
        q0 = [float(p.q[0][0]) for p in base]
        assert [p.info["stop_q"] for p in base] == pytest.approx(q0)
        low = min(q0) * 0.5
        sure = PanoVLNPolicy.from_config(_cfg(f"policy.stop_verifier={verifiers['always']}",
                                              "policy.stop_verifier_threshold=0.5",
                                              "policy.stop_verifier_confirm=0.9",
                                              f"policy.stop_verifier_confirm_q={low}"))
        doubt = PanoVLNPolicy.from_config(_cfg(f"policy.stop_verifier={verifiers['never']}",
                                               "policy.stop_verifier_confirm=0.9",
                                               f"policy.stop_verifier_confirm_q={low}"))
        strict = PanoVLNPolicy.from_config(_cfg(f"policy.stop_verifier={verifiers['always']}",
                                                "policy.stop_verifier_confirm=0.9",
                                                f"policy.stop_verifier_confirm_q={max(q0) * 1.5}"))
        forced, vetoed, kept = sure.plan_batch(_inputs()), doubt.plan_batch(_inputs()), strict.plan_batch(_inputs())
    assert all(p.actions[0] == "stop" for p in forced)
    assert all(np.allclose(a.q[0], b.q[0], atol=1e-6) for a, b in zip(forced, base))  # q itself is unchanged
    assert all("stop" not in p.actions for p in vetoed)
    assert [p.actions for p in kept] == [p.actions for p in base]  # its q(stop) is below the confirm q


def test_confirm_below_the_veto_threshold_is_refused(verifiers):
    with pytest.raises(ConfigError) as e:
        PanoVLNPolicy.from_config(_cfg(f"policy.stop_verifier={verifiers['always']}",
                                       "policy.stop_verifier_threshold=0.9", "policy.stop_verifier_confirm=0.5"))
    assert e.value.where == "policy.stop_verifier_confirm" and "threshold" in e.value.fix
