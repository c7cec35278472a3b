"""``tracking``: none / tensorboard / wandb (offline) trackers, the tracker.json record, missing extras."""

from __future__ import annotations

import json
import sys

import pytest

from panovln_cli.errors import ConfigError, MissingDependencyError
from panovln_cli.tracking import TRACKER_FILE, Tracker, _scalars, open_tracker, require_tracker


def tb_scalars(logdir) -> dict[str, list[tuple[int, float]]]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(logdir))
    acc.Reload()
    return {t: [(e.step, e.value) for e in acc.Scalars(t)] for t in acc.Tags()["scalars"]}


def test_none_tracker_writes_nothing(tmp_path):
    t = open_tracker("none", tmp_path / "run", job="eval")
    assert type(t) is Tracker and t.run_id is None
    t.log({"a": 1.0}, 1)
    t.summary({"a": 1.0})
    t.finish()
    assert not (tmp_path / "run").exists()
    with pytest.raises(ConfigError, match="unknown tracker 'mlflow'") as e:
        open_tracker("mlflow", tmp_path, job="train")
    assert e.value.where == "train.tracker" and "wandb" in e.value.fix


def test_scalars_flatten_and_drop_non_numbers():
    vals = {"loss": 1.5, "lr": {"vision": 2e-6, "language": 2e-5}, "ok": True, "name": "x", "ne": float("inf")}
    assert _scalars(vals) == {"loss": 1.5, "lr/vision": 2e-6, "lr/language": 2e-5, "ok": 1.0}


def test_tensorboard_tracker(tmp_path):
    pytest.importorskip("tensorboard")
    run = tmp_path / "run"
    with open_tracker("tensorboard", run, job="train") as t:
        for step in (1, 2, 3):
            t.log({"train/loss": 1.0 / step, "train/lr": {"vision": 1e-3 * step}}, step)
        t.summary({"train/steps": 3})
    rec = json.loads((run / TRACKER_FILE).read_text())
    assert rec["tracker"] == "tensorboard" and rec["dir"] == str(run / "tensorboard") and rec["run_id"]
    s = tb_scalars(run / "tensorboard")
    assert [v for _, v in s["train/loss"]] == pytest.approx([1.0, 0.5, 1 / 3])
    assert [st for st, _ in s["train/lr/vision"]] == [1, 2, 3]
    assert s["summary/train/steps"] == [(0, 3.0)]


def test_wandb_offline_tracker_records_run_id_and_resumes(tmp_path, monkeypatch):
    pytest.importorskip("wandb")
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    monkeypatch.delenv("WANDB_DIR", raising=False)
    monkeypatch.delenv("WANDB_PROJECT", raising=False)
    run = tmp_path / "run"
    with open_tracker("wandb", run, job="eval", project="panovln-test", config={"eval": {"batch": 8}}) as t:
        t.log({"eval/SR": 50.0, "eval/SPL": 40.0}, 1)
        t.summary({"eval/SR": 50.0})
    rec = json.loads((run / TRACKER_FILE).read_text())
    assert rec["tracker"] == "wandb" and rec["project"] == "panovln-test" and rec["mode"] == "offline"
    offline = list((run / "wandb").glob(f"offline-run-*-{rec['run_id']}"))
    assert len(offline) == 1 and list(offline[0].glob("*.wandb"))
    with open_tracker("wandb", run, job="eval", project="panovln-test") as t2:  # a resumed run: same id
        assert t2.run_id == rec["run_id"]
        t2.log({"eval/SR": 60.0}, 2)


@pytest.mark.parametrize("kind, module", [("wandb", "wandb"), ("tensorboard", "torch.utils.tensorboard")])
def test_missing_extra_names_it(tmp_path, monkeypatch, kind, module):
    monkeypatch.setitem(sys.modules, module, None)  # import raises ImportError
    monkeypatch.setitem(sys.modules, kind, None)
    with pytest.raises(MissingDependencyError) as e:
        open_tracker(kind, tmp_path / "run", job="eval")
    assert e.value.exit_code == 2 and f'pip install "panovln[{kind}]"' in e.value.fix
    assert f"eval.tracker={kind}" in e.value.what
    with pytest.raises(MissingDependencyError, match=kind):
        require_tracker(kind, "train")
    require_tracker("none", "train")
    assert not (tmp_path / "run" / TRACKER_FILE).exists()
