"""eval.tracker: running SR/SPL per finished episode and the final summary; missing extras fail early."""

from __future__ import annotations

import json
import sys

import pytest
from eval_fakes import PlaneSim, episodes, patch_evaluation

from panovln_cli.config import load_config
from panovln_cli.errors import MissingDependencyError
from panovln_cli.evaluation import evaluate as ev


@pytest.fixture
def fake(monkeypatch):
    eps = episodes(4)
    patch_evaluation(monkeypatch, eps, PlaneSim)
    return eps


def test_tensorboard_eval_tracker(fake, tmp_path):
    pytest.importorskip("tensorboard")
    from test_tracking import tb_scalars

    run = tmp_path / "run"
    res = ev.evaluate(load_config(None, ["policy.name=oracle", "eval.tracker=tensorboard"]), run)
    s = tb_scalars(run / "tensorboard")
    assert [st for st, _ in s["eval/SR"]] == [1, 2, 3, 4]
    assert s["eval/SR"][-1][1] == pytest.approx(res.summary.SR)
    assert s["eval/SPL"][-1][1] == pytest.approx(res.summary.SPL)
    assert s["summary/eval/SR"][0][1] == pytest.approx(res.summary.SR)
    assert json.loads((run / "tracker.json").read_text())["tracker"] == "tensorboard"
    # the tracker is free to change on resume
    ev.evaluate(load_config(None, ["policy.name=oracle"]), run)


def test_missing_extra_fails_before_the_run(fake, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "wandb", None)
    with pytest.raises(MissingDependencyError, match="wandb") as e:
        ev.evaluate(load_config(None, ["policy.name=oracle", "eval.tracker=wandb"]), tmp_path / "run")
    assert 'panovln[wandb]' in e.value.fix and not (tmp_path / "run").exists()
