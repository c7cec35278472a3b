"""console.py: printed paths stay whole without a terminal; tables never cut identity columns."""

from __future__ import annotations

from panovln_cli import console as con


def test_plain_never_wraps_or_eats_brackets(capsys):
    path = "/tmp/" + "very-long-directory-name/" * 8 + "[b]run[/b]/episodes.jsonl"
    assert len(path) > 120
    con.plain(f"run directory: {path}")
    con.plain(f"written to {path}", err=False)
    cap = capsys.readouterr()
    assert cap.err == f"run directory: {path}\n"
    assert cap.out == f"written to {path}\n"


def test_console_lines_are_soft_wrapped(capsys):
    cmd = "panovln train --set 'train.data=[/tmp/" + "x" * 90 + "/episodes/train]' --set sim.scenes_dir=/tmp/s"
    con.stdout.print(cmd, markup=False)
    assert capsys.readouterr().out == cmd + "\n"  # one line: it can be copied as is


def test_table_keeps_long_names_whole(capsys):
    names = ["tables/data-composition/r2r-vlnce-dagger-panovln", "runs/eval/ablation-fixed-12-actions-seed0"]
    rows = [[n, "a description long enough to need most of the eighty columns of a CI log"] for n in names]
    con.stdout.print(con.table("presets", ["preset", "description"], rows))
    out = capsys.readouterr().out
    assert "…" not in out
    for n in names:
        assert n in out


def test_plain_progress_shows_no_rate_from_a_microsecond(capsys):
    with con.progress("houses", 9) as update:  # no terminal under pytest: plain lines
        update(1, info="house_000")
    first = capsys.readouterr().err.splitlines()[0]
    assert first.startswith("houses: 1/9") and "-/s" in first and "ETA" not in first


def test_progress_rate_ignores_the_work_a_resumed_run_jumps_over(capsys, monkeypatch):
    import time as _time

    now = [100.0]
    monkeypatch.setattr(_time, "monotonic", lambda: now[0])
    monkeypatch.setattr(con, "LOG_EVERY_S", 0.0)
    with con.progress("train", 9000) as update:
        update(2001)  # resumed at step 2001: the baseline, not 2001 items in no time
        now[0] += 10
        update(40)
        now[0] += 10
        update(40)
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith("train: 2001/9000") and "-/s" in lines[0]
    assert "4.00/s" in lines[1] and "ETA 0:28:59" in lines[1]  # (9000 - 2041) / 4 per s
    assert "4.00/s" in lines[2] and "ETA 0:28:49" in lines[2]
