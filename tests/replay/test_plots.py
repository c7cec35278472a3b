import csv

import numpy as np
import pytest
from replay_fakes import assert_not_blank, make_plot_runs, make_record, make_run, read_png

from panovln_cli.errors import DataError
from panovln_cli.replay.plots import data_source_and_size, make_plot
from panovln_cli.rundir import RunDir


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    return make_plot_runs(tmp_path_factory.mktemp("plots"))


def _rows(p):
    with open(p) as f:
        return list(csv.DictReader(f))


def _count(img, rgb, tol=40):
    return int((np.abs(img.astype(int) - np.array(rgb)).sum(axis=2) < tol).sum())


def test_uncertainty_plot(runs, tmp_path):
    res = make_plot("uncertainty", runs["horizon"][:2], tmp_path)
    img = read_png(res["png"])
    assert_not_blank(img, 20)
    rows = _rows(res["csv"])
    h4 = [r for r in rows if r["run"] == runs["horizon"][0].name]
    assert [int(r["position"]) for r in h4] == [1, 2, 3, 4]
    raw = [p["uncertainty"] for p in make_record(horizon=4, executed=4)["plans"]]
    assert float(h4[0]["mean"]) == pytest.approx(np.mean([u[0] for u in raw]), rel=1e-4)
    assert _count(img, (31, 90, 230)) > 100  # the first series is blue


def test_horizon_plot(runs, tmp_path):
    res = make_plot("horizon", runs["horizon"], tmp_path)
    img = read_png(res["png"])
    assert_not_blank(img, 20)
    assert (
        _count(img, (31, 90, 230)) > 100 and _count(img, (230, 126, 34)) > 100
    )  # ERP blue, perspective orange
    rows = {(r["observation"], int(r["horizon"])): float(r["SR"]) for r in _rows(res["csv"])}
    assert rows[("erp", 18)] == 60.0 and rows[("perspective", 4)] == 45.0 and len(rows) == 6


def test_data_scale_plot(runs, tmp_path):
    res = make_plot("data-scale", runs["scale"], tmp_path, metric="SR")
    assert_not_blank(read_png(res["png"]), 20)
    rows = _rows(res["csv"])
    assert {r["source"] for r in rows} == {"ours", "r2r"}
    assert sorted({int(r["train_size"]) for r in rows}) == [1000, 4000, 16000]


def test_data_source_from_training_run(tmp_path):
    import json

    train = make_run(tmp_path / "train", overrides=["train.data=[r2r:train@3000,synthetic:train@1000]"])
    (train / "ckpt").mkdir()
    ev = make_run(tmp_path / "ev", overrides=[f"policy.checkpoint={train / 'ckpt'}"], summary={"SR": 1.0})
    assert data_source_and_size(RunDir(ev)) == ("r2r:train+synthetic:train", 4000)
    # without @N everywhere the size comes from the training run's summary
    train2 = make_run(tmp_path / "train2", overrides=["train.data=[r2r:train@3000,synthetic:train]"])
    (train2 / "summary.json").write_text(json.dumps({"train_episodes": 1234}))
    ev2 = make_run(tmp_path / "ev2", overrides=[f"policy.checkpoint={train2}"], summary={"SR": 1.0})
    assert data_source_and_size(RunDir(ev2)) == ("r2r:train+synthetic:train", 1234)
    # ... or from the samples.json that 'panovln train' writes
    train4 = make_run(tmp_path / "train4", overrides=["train.data=[r2r:train]"])
    (train4 / "samples.json").write_text(json.dumps({"samples": 9000, "episodes": 777}))
    ev4 = make_run(tmp_path / "ev4", overrides=[f"policy.checkpoint={train4}"], summary={"SR": 1.0})
    assert data_source_and_size(RunDir(ev4)) == ("r2r:train", 777)
    # an explicit label on the eval run wins
    ev3 = make_run(
        tmp_path / "ev3",
        overrides=[f"policy.checkpoint={train / 'ckpt'}", "replay.data_source=ours", "replay.train_size=77"],
        summary={"SR": 1.0},
    )
    assert data_source_and_size(RunDir(ev3)) == ("ours", 77)
    bare = make_run(tmp_path / "bare", summary={"SR": 1.0})
    with pytest.raises(DataError, match="training-set size") as e:
        data_source_and_size(RunDir(bare))
    assert "replay.train_size" in e.value.fix


def test_turns_plot(runs, tmp_path):
    res = make_plot("turns", runs["stats"], tmp_path)
    assert_not_blank(read_png(res["png"]), 20)
    assert res["total"] == 1000 and sum(float(r["percent"]) for r in _rows(res["csv"])) == pytest.approx(
        100.0
    )


def test_plot_errors(runs, tmp_path):
    with pytest.raises(DataError, match="unknown plot"):
        make_plot("nope", runs["horizon"], tmp_path)
    with pytest.raises(DataError, match="at least one"):
        make_plot("horizon", [], tmp_path)
    with pytest.raises(DataError, match="no 'XYZ'"):
        make_plot("horizon", runs["horizon"][:1], tmp_path, metric="XYZ")
    nosum = make_run(tmp_path / "nosum")
    with pytest.raises(DataError, match="summary.json"):
        make_plot("horizon", [nosum], tmp_path)
