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


def _tracked(monkeypatch, capsys, tracker, calls):
    monkeypatch.setattr(con, "LOG_EVERY_S", 0.0)
    with tracker as cb:
        for c in calls:
            cb(*c)
    return capsys.readouterr().err.splitlines()


def test_tracker_turns_absolute_counts_into_advances(capsys, monkeypatch):
    lines = _tracked(monkeypatch, capsys, con.Tracker("houses"),
                     [(1, 4, "house_000"), (2, 4, "house_001"), (4, 4, "house_003")])
    assert [ln.split("  ")[0] for ln in lines] == ["houses: 1/4", "houses: 2/4", "houses: 4/4"]
    assert lines[0].endswith("house_000") and lines[-1].endswith("house_003")


def test_tracker_phases_count_on_to_total_times_phases(capsys, monkeypatch):
    calls = [(1, 3, "frames"), (2, 3, "frames"), (3, 3, "frames"), (1, 3, "rerun"), (2, 3, "rerun"), (3, 3, "rerun")]
    lines = _tracked(monkeypatch, capsys, con.Tracker("frames", phases=2), calls)
    assert [ln.split("  ")[0] for ln in lines] == [f"frames: {i}/6" for i in range(1, 7)]


def test_tracker_opens_one_bar_per_named_phase(capsys, monkeypatch):
    started = []
    t = con.Tracker(on_start=lambda: started.append(1))
    lines = _tracked(monkeypatch, capsys, t, [(1, 2, "render: scene a"), (2, 2, "render: scene b"),
                                              (5, 10, "train: loss 1.0"), (10, 10, "train: loss 0.5")])
    assert [ln.split("  ")[0] for ln in lines] == ["render: 1/2", "render: 2/2", "train: 5/10", "train: 10/10"]
    assert lines[1].endswith("scene b") and lines[3].endswith("loss 0.5") and started == [1]


def test_tracker_disabled_and_untitled_info(capsys, monkeypatch):
    assert _tracked(monkeypatch, capsys, con.Tracker(enabled=False), [(1, 2, "train: x")]) == []
    lines = _tracked(monkeypatch, capsys, con.Tracker(), [(1, 3, "recovery roll-outs")])
    assert lines[0].startswith("train: 1/3") and lines[0].endswith("recovery roll-outs")
