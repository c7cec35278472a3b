from hypothesis import given, settings
from hypothesis import strategies as st

from panovln_cli.actions import FORWARD, LEFT, RIGHT, STOP
from panovln_cli.config.sections.data import SAMPLE_STRIDE, DataConfig
from panovln_cli.config.sections.policy import PREDICTION_HORIZON
from panovln_cli.sampling import (
    decision_states,
    expert_target,
    grid_states,
    normalise_actions,
    random_states,
    select_states,
    select_states_from_config,
    target_overlap,
    termination_states,
    turn_onset_states,
)

F, L, R, S = FORWARD, LEFT, RIGHT, STOP


def test_paper_constants():
    assert SAMPLE_STRIDE == 6 and PREDICTION_HORIZON == 18
    assert target_overlap(1, 18) == 17 and target_overlap(SAMPLE_STRIDE, 18) == 12


def test_normalise_appends_stop_once():
    assert normalise_actions([F, F]) == [F, F, S]
    assert normalise_actions([F, S]) == [F, S]
    assert normalise_actions([]) == [S]


def test_grid():
    assert grid_states(13, 6) == [0, 6, 12]
    assert grid_states(12, 6) == [0, 6]
    assert grid_states(0, 6) == []


def test_turn_onsets_need_sustained_runs():
    acts = [F, L, F, R, R, R, F, L, L, F, R, S]
    assert turn_onset_states(acts, 2) == [3, 7]
    assert turn_onset_states(acts, 1) == [1, 3, 7, 10]
    # a left run directly followed by a right run: two onsets
    assert turn_onset_states([L, L, R, R, F], 2) == [0, 2]


def test_termination_states():
    assert termination_states(10, 3) == [6, 7, 8, 9]
    assert termination_states(10, 0) == [9]
    assert termination_states(2, 5) == [0, 1]


def test_decision_is_union():
    acts = [F] * 10 + [L] * 3 + [F] * 10 + [S]  # 24 states
    got = decision_states(acts, stride=6, turn_min_actions=2, termination_window=3)
    assert got == sorted({0, 6, 12, 18} | {10} | {20, 21, 22, 23})


def test_random_is_seeded_and_distinct():
    a = random_states(50, 5, seed=1, key="ep1")
    assert a == random_states(50, 5, seed=1, key="ep1")
    assert len(set(a)) == 5 and all(0 <= i < 50 for i in a)
    assert a != random_states(50, 5, seed=1, key="ep2") or a != random_states(50, 5, seed=2, key="ep1")
    assert random_states(3, 10, seed=0, key="x") == [0, 1, 2]


def test_expert_target_pads_with_stop():
    acts = [F, F, L, S]
    assert expert_target(acts, 0, 6) == [F, F, L, S, S, S]
    assert expert_target(acts, 3, 3) == [S, S, S]
    assert expert_target([F, F], 1, 3) == [F, S, S]  # stop appended


def test_select_from_config():
    acts = [F] * 30 + [S]
    cfg = DataConfig()
    assert select_states_from_config(acts, cfg) == decision_states(acts)
    rnd = select_states_from_config(acts, cfg.model_copy(update={"sampling": "random"}), key="e")
    assert len(rnd) == cfg.random_samples_per_episode


@settings(max_examples=60, deadline=None)
@given(st.lists(st.sampled_from([F, L, R]), max_size=80), st.integers(1, 10), st.integers(1, 4),
       st.integers(0, 5))
def test_decision_properties(acts, stride, min_run, window):
    states = decision_states(acts, stride=stride, turn_min_actions=min_run, termination_window=window)
    n = len(normalise_actions(acts))
    assert states == sorted(set(states)) and all(0 <= s < n for s in states)
    assert set(grid_states(n, stride)) <= set(states)
    assert n - 1 in states  # the stop state is always supervised
    for s in states:
        assert len(expert_target(acts, s, 18)) == 18
    assert select_states(acts, "random", random_n=3, key="k") == select_states(acts, "random", random_n=3, key="k")
