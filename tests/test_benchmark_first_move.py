"""benchmarks/first_move.py: its geometry on hand-made paths (the script prints numbers; these check them)."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

_spec = importlib.util.spec_from_file_location("first_move", Path(__file__).parents[1] / "benchmarks" / "first_move.py")
fm = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fm)

REF = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0]])  # 8 m: east 4 m, then north 4 m


def test_first_clause_kind():
    assert fm.first_clause_kind("Make a U-turn, then bear left.") == "around"
    assert fm.first_clause_kind("Turn left and walk to the door.") == "left"
    assert fm.first_clause_kind("Bear right. Then turn left.") == "right"
    assert fm.first_clause_kind("Walk forward, then turn left.") == "other"
    assert fm.first_clause_kind("Leftover words do not count.") == "other"


def test_initial_direction():
    east = np.array([[0, 0], [0.5, 0.1], [1.0, 0.2]])
    north = np.array([[0, 0], [0.1, 0.5], [0.2, 1.0]])
    assert fm.initial_direction_ok(east, REF, 0.75, 45)
    assert not fm.initial_direction_ok(north, REF, 0.75, 45)
    assert fm.initial_direction_ok(north, REF, 0.75, 90)  # 90°-ish apart, inside a 90° cone: 78.7° here
    assert not fm.initial_direction_ok(np.zeros((5, 2)), REF, 0.75, 45)  # never left the start


def test_covered_before_leaving():
    on_route = np.array([[0, 0], [2, 0], [4, 0], [4, 2], [4, 4]])
    assert fm.covered_before_leaving(on_route, REF, 1.5) is None
    # follows 3 m east, then heads south: 3 m of 8 covered when it is first > 1.5 m off
    veer = np.array([[0, 0], [3, 0], [3, -1], [3, -2]])
    assert fm.covered_before_leaving(veer, REF, 1.5) == pytest.approx(3 / 8)
    d, along = fm.project(np.array([4.5, 2.0]), REF, np.array([0.0, 4.0, 8.0]))
    assert d == pytest.approx(0.5) and along == pytest.approx(6.0)
