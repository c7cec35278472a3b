"""The input-free action prior: the loss floor of a policy that ignores its observations."""

from __future__ import annotations

import math

import pytest

from panovln_cli.training.prior import input_free_prior


def test_a_deterministic_continuation_costs_nothing():
    # every target is forward×k then stop: given the position and the words so far, only the
    # first word and the forward->stop switch are uncertain
    targets = [["forward"] * k + ["stop"] * (6 - k) for k in (2, 4)] * 10
    p = input_free_prior(targets, context=8)
    # position 2: forward or stop with 1/2 each, every other position is determined
    assert p["nll"] == pytest.approx(math.log(2) / 6)
    assert p["accuracy"] == pytest.approx(11 / 12)


def test_first_words_cost_their_entropy_without_context():
    targets = [["left"], ["right"], ["right"], ["forward"]]
    p = input_free_prior(targets, context=0)
    expected = -(math.log(0.25) + 2 * math.log(0.5) + math.log(0.25)) / 4
    assert p["nll"] == pytest.approx(expected)
    assert p["accuracy"] == pytest.approx(0.5)


def test_more_context_never_costs_more():
    targets = [["forward", "left", "forward", "right", "forward", "left"],
               ["forward", "left", "forward", "left", "forward", "left"],
               ["left", "left", "forward", "right", "forward", "stop"]]
    nlls = [input_free_prior(targets, context=k)["nll"] for k in range(6)]
    assert all(b <= a + 1e-12 for a, b in zip(nlls, nlls[1:]))
    assert input_free_prior([])["nll"] != input_free_prior([])["nll"]  # nan for no targets
    with pytest.raises(ValueError):
        input_free_prior(targets, context=-1)
