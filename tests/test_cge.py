
import pytest

from panovln_cli import cge
from panovln_cli.config.sections.cge import CgeConfig


def test_paper_defaults():
    cfg = CgeConfig()
    assert cfg.budget == 1.2 and cfg.min_execution == 4 and cfg.strategy == "cge"
    assert cge.CGE_BUDGET == 1.2 and cge.CGE_MIN_EXECUTION == 4


def test_cge_extends_while_within_budget():
    u = [0.1, 0.1, 0.1, 0.1, 0.2, 0.3, 0.5, 0.1]  # cumsum .1 .2 .3 .4 .6 .9 1.4
    assert cge.cge_length(u, 1.2, 4) == 6


def test_cge_budget_exactly_b_is_included():
    u = [0.3, 0.3, 0.3, 0.3, 0.3]  # U(4) == 1.2 (up to float rounding)
    assert cge.cge_length(u, 1.2, 1) == 4
    u = [0.5, 0.5, 0.2, 0.1]  # U(3) = 1.2 exactly in floats
    assert cge.cge_length(u, 1.2, 1) == 3


def test_cge_min_execution_even_when_uncertain():
    u = [2.0] * 18
    assert cge.cge_length(u, 1.2, 4) == 4


def test_cge_emin_larger_than_horizon():
    assert cge.cge_length([5.0, 5.0, 5.0], 1.2, 4) == 3


def test_cge_confident_executes_everything():
    assert cge.cge_length([0.0] * 18, 1.2, 4) == 18


def test_cge_budget_beyond_emin_uses_cumulative_from_start():
    # E_min does not reset the budget: U counts from position 1
    u = [0.4, 0.4, 0.4, 0.4, 0.0]  # U(3)=1.2, U(4)=1.6 > B, so E = max(E_min=4, 3) = 4
    assert cge.cge_length(u, 1.2, 4) == 4


def test_cge_rejects_bad_input():
    with pytest.raises(ValueError):
        cge.cge_length([], 1.2, 4)
    with pytest.raises(ValueError):
        cge.cge_length([-0.1], 1.2, 4)


def test_stop_inside_prefix_ends_execution():
    actions = ["forward", "left", "stop", "forward", "forward", "right"]
    assert cge.truncate_at_stop(actions, 6) == 3
    assert cge.truncate_at_stop(actions, 2) == 2
    assert cge.truncate_at_stop(["stop"] * 18, 4) == 1


def test_fixed_and_random_strategies():
    assert cge.FixedK(6).select([0.0] * 18) == 6
    assert cge.FixedK(24).select([0.0] * 18) == 18
    r = cge.RandomK(1, None, seed=3)
    picks = [r.select([0.0] * 18, key=("ep", i)) for i in range(400)]
    assert min(picks) == 1 and max(picks) == 18
    again = [r.select([0.0] * 18, key=("ep", i)) for i in range(400)]
    assert picks == again  # seeded per key: sharded / resumed runs agree
    other = [cge.RandomK(1, None, seed=4).select([0.0] * 18, key=("ep", i)) for i in range(400)]
    assert picks != other


def test_make_strategy_from_config():
    assert isinstance(cge.make_strategy(CgeConfig()), cge.CGE)
    assert cge.make_strategy(CgeConfig(strategy="fixed", fixed_k=12)).select([1.0] * 18) == 12
    assert isinstance(cge.make_strategy(CgeConfig(strategy="random")), cge.RandomK)
    assert cge.describe(cge.FixedK(1)) == "Fixed: 1 action"
