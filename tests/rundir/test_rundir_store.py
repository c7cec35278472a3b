import json

import pytest
from replay_fakes import make_record, make_run

from panovln_cli.errors import DataError
from panovln_cli.rundir import RunDir


def test_open_and_find_episode(tmp_path):
    run = RunDir(make_run(tmp_path / "run", [make_record("3"), make_record("7")]))
    rec = run.episode(7)  # integer ids are matched as strings
    assert rec.episode_id == "7" and len(rec.positions) == len(rec.geodesic_to_goal) == len(rec.actions) + 1
    assert rec.metrics["success"] == 1.0
    assert rec.plan_at(0)[0] == 0 and rec.plan_at(7)[0] == 1
    assert run.cfg_value("policy.horizon") == 18


def test_unknown_episode_lists_ids(tmp_path):
    run = RunDir(make_run(tmp_path / "run", [make_record("3")]))
    with pytest.raises(DataError, match="episode '99'") as e:
        run.episode("99")
    assert "3" in e.value.fix


def test_missing_field_is_data_error(tmp_path):
    rec = make_record()
    del rec["positions"], rec["plans"]
    run = RunDir(make_run(tmp_path / "run", [rec]))
    with pytest.raises(DataError, match="positions, .*plans") as e:
        run.episode("7")
    assert "episodes.jsonl: line 1" in e.value.where


def test_mismatched_lengths(tmp_path):
    rec = make_record()
    rec["geodesic_to_goal"] = rec["geodesic_to_goal"][:-1]
    with pytest.raises(DataError, match="geodesic_to_goal"):
        RunDir(make_run(tmp_path / "run", [rec])).episode("7")


def test_major_version_mismatch(tmp_path):
    with pytest.raises(DataError, match="incompatible") as e:
        RunDir(make_run(tmp_path / "run", version="9.1.0"))
    assert e.value.where.endswith("meta.json")


def test_not_a_run(tmp_path):
    with pytest.raises(DataError, match="not found"):
        RunDir(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(DataError, match="meta.json"):
        RunDir(tmp_path / "empty")
    run = make_run(tmp_path / "r")
    (run / "episodes.jsonl").unlink()
    with pytest.raises(DataError, match="episodes.jsonl"):
        RunDir(run)
    meta = json.loads((run / "meta.json").read_text())
    del meta["version"]
    (run / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(DataError, match="version"):
        RunDir(run, require_episodes=False)


def test_missing_config_is_one_clear_error_raw_and_validated(tmp_path):
    run = RunDir(make_run(tmp_path / "run", [make_record("3")]))
    (run.path / "config.resolved.yaml").unlink(missing_ok=True)
    for attr in ("config_raw", "config"):
        with pytest.raises(DataError, match="no config.resolved.yaml") as e:
            getattr(run, attr)
        assert "panovln eval" in e.value.fix
