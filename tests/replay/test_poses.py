import math

import numpy as np
from replay_fakes import make_record, simulate

from panovln_cli.replay.poses import integrate_headings, record_headings, record_states
from panovln_cli.rundir import parse_record


def _rec(**drop):
    raw = make_record()
    for k in drop:
        raw.pop(k, None)
    return raw, parse_record(raw, "test")


def test_headings_from_start_rotation_match_simulation():
    raw, rec = _rec()
    _, heads = simulate(raw["positions"][0], math.radians(-90), raw["actions"])
    np.testing.assert_allclose(record_headings(rec), heads, atol=1e-9)
    states = record_states(rec)
    assert len(states) == len(rec.positions)
    np.testing.assert_allclose(states[5].position, rec.positions[5])


def test_headings_guessed_from_first_forward_move():
    raw, rec = _rec(start_rotation=True)
    _, heads = simulate(raw["positions"][0], math.radians(-90), raw["actions"])
    np.testing.assert_allclose(record_headings(rec), heads, atol=1e-9)


def test_guess_undoes_turns_before_first_move():
    actions = [2, 2, 1, 1, 0]  # two lefts then forward
    raw = make_record(actions=actions, heading=0.3)
    raw.pop("start_rotation")
    rec = parse_record(raw, "t")
    np.testing.assert_allclose(record_headings(rec)[0], 0.3, atol=1e-9)


def test_explicit_headings_win_and_integration_pads():
    raw, _ = _rec()
    raw["headings"] = [0.1] * len(raw["positions"])
    assert np.allclose(record_headings(parse_record(raw, "t")), 0.1)
    h = integrate_headings(0.0, [2, 3, 3], 6)
    np.testing.assert_allclose(h, np.radians([0, 15, 0, -15, -15, -15]))
