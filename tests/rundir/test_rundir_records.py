"""rundir/records.py: a corrupt episode record is one clear DataError, never NaN metrics."""

from __future__ import annotations

import math

import pytest

from panovln_cli.errors import DataError
from panovln_cli.rundir import validate_record


def _rec(**kw):
    rec = {"episode_id": 3, "scene_id": "s.glb", "instruction": "go", "positions": [[0, 0, 0], [0.25, 0, 0]],
           "geodesic_to_goal": [1.0, math.inf], "reference_locations": [[0, 0, 0], [1, 0, 0]],
           "actions": [1], "stop_called": False, "plans": []}
    rec.update(kw)
    return rec


def test_a_good_record_passes_with_a_string_id_and_infinite_distance():
    assert validate_record(_rec(), "x:1")["episode_id"] == "3"


@pytest.mark.parametrize("bad", [
    {"positions": [[0, 0, 0], [math.nan, 0, 0]]},
    {"positions": [[0, 0, 0], [0, 0]]},
    {"positions": [[0, 0, 0], ["a", 0, 0]]},
    {"reference_locations": [[math.inf, 0, 0]]},
    {"geodesic_to_goal": [1.0, math.nan]},
    {"geodesic_to_goal": [1.0, "far"]},
])
def test_non_finite_or_malformed_traces_name_the_line(bad):
    with pytest.raises(DataError) as e:
        validate_record(_rec(**bad), "RUN/episodes.jsonl:7")
    assert e.value.where == "RUN/episodes.jsonl:7" and e.value.fix


def test_one_plan_schema_for_every_reader():
    """DESIGN §4.2: a plan is {step, actions, uncertainty, executed, latency_s}; the replay's view checks it."""
    from panovln_cli.rundir import PLAN_FIELDS, parse_record

    assert PLAN_FIELDS == ("step", "actions", "uncertainty", "executed", "latency_s")
    plan = {"step": 0, "actions": ["forward"], "uncertainty": [0.1], "executed": 1, "latency_s": 0.01}
    assert parse_record(_rec(plans=[plan]), "x:1").plans == [plan]
    with pytest.raises(DataError, match="latency_s"):
        parse_record(_rec(plans=[{k: v for k, v in plan.items() if k != "latency_s"}]), "x:1")
