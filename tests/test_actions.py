import math

import numpy as np

from panovln_cli import actions as A


def test_ids_are_vln_ce():
    assert A.ACTIONS == ("stop", "forward", "left", "right")
    assert (A.STOP, A.FORWARD, A.LEFT, A.RIGHT) == (0, 1, 2, 3)
    assert A.FORWARD_STEP_M == 0.25 and A.TURN_ANGLE_DEG == 15.0


def test_parse_exact():
    p = A.parse_actions("forward forward left right " + "forward " * 14, 18)
    assert len(p.actions) == 18 and not p.repaired


def test_parse_too_few_pads_with_stop():
    p = A.parse_actions("forward left", 5)
    assert p.actions == ("forward", "left", "stop", "stop", "stop") and p.repaired


def test_parse_too_many_truncates():
    p = A.parse_actions("forward " * 20, 18)
    assert p.actions == ("forward",) * 18 and any("truncated" in r for r in p.repairs)


def test_parse_unknown_words_dropped_and_aliases_mapped():
    p = A.parse_actions("Forward, jump TURN_LEFT right.", 4)
    assert p.actions == ("forward", "left", "right", "stop")
    assert any("jump" in r for r in p.repairs) and any("turn_left" in r for r in p.repairs)


def test_parse_after_stop_is_stop():
    p = A.parse_actions("forward stop left left", 4)
    assert p.actions == ("forward", "stop", "stop", "stop") and p.repaired


def test_parse_garbage_is_all_stop():
    p = A.parse_actions("I cannot help with that", 3)
    assert p.actions == ("stop",) * 3 and p.repaired


def test_pad_with_stop():
    assert A.pad_with_stop([1, 2], 4) == [1, 2, 0, 0]
    assert A.pad_with_stop([1] * 20, 18) == [1] * 18


def test_uncertainty_is_neg_log_normalised_over_four_actions():
    logits = np.array([[0.0, 1.0, 2.0, 3.0], [5.0, 5.0, 5.0, 5.0]])
    q = A.normalise_over_actions(logits)
    assert np.allclose(q.sum(1), 1.0)
    u = A.action_uncertainty(q, [3, 0])
    expected0 = -(3.0 - math.log(sum(math.exp(z) for z in (0, 1, 2, 3))))
    assert np.isclose(u[0], expected0) and np.isclose(u[1], math.log(4))
