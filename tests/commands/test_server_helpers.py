"""``commands/_server.sh``: the trial helpers the robot recipes share (a finished trial is skipped, an
interrupted one is set aside, never counted, and run again)."""

from __future__ import annotations

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HELPERS = ROOT / "commands" / "_server.sh"
END = '{"t": 5.9, "event": "end", "reason": "stop", "success": true, "ne": 1.2, "calls": 3}\n'
REQUEST = '{"t": 1.0, "event": "request", "call": 1, "step": 0, "frames": 1}\n'


def _bash(script: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "-c", f'source "{HELPERS}"\n{script}'], cwd=cwd, capture_output=True, text=True,
                          timeout=60)


def test_trial_done_needs_the_end_event_as_the_last_line(tmp_path):
    (tmp_path / "done").mkdir()
    (tmp_path / "done" / "TRIAL.jsonl").write_text(REQUEST + END)
    (tmp_path / "cut").mkdir()
    (tmp_path / "cut" / "TRIAL.jsonl").write_text(END.replace('"end"', '"start"') + REQUEST)
    (tmp_path / "empty").mkdir()
    r = _bash('for d in done cut empty missing; do if trial_done "$d"; then echo "$d yes"; else echo "$d no"; fi; done',
              tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split("\n")[:4] == ["done yes", "cut no", "empty no", "missing no"]


def test_an_interrupted_trial_is_kept_aside_and_its_place_freed(tmp_path):
    (tmp_path / "sync-cge" / "152").mkdir(parents=True)
    (tmp_path / "sync-cge" / "152" / "TRIAL.jsonl").write_text(REQUEST)
    r = _bash('set_aside_trial sync-cge/152 interrupted/sync-cge && set_aside_trial sync-cge/153 interrupted/sync-cge',
              tmp_path)
    assert r.returncode == 0, r.stderr
    assert not (tmp_path / "sync-cge" / "152").exists()
    moved = list((tmp_path / "interrupted" / "sync-cge").iterdir())
    assert len(moved) == 1 and moved[0].name.startswith("152.")
    assert (moved[0] / "TRIAL.jsonl").read_text() == REQUEST  # the partial log is kept as it was
    assert "was interrupted" in r.stdout and "153" not in r.stdout  # a trial never started is left alone
    assert list(tmp_path.glob("sync-cge/*/TRIAL.jsonl")) == []  # the tables' glob no longer counts it


def test_running_the_helpers_directly_is_refused():
    r = subprocess.run(["bash", str(HELPERS)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "sourced" in r.stderr
