"""``panovln replay`` end to end through the CLI (fake 'mesh' backend, hand-made runs)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "replay"))
from replay_fakes import FakeSim, make_plot_runs, make_record, make_run, make_trial

from panovln_cli.cli import main


@pytest.fixture
def fake_mesh(monkeypatch):
    from panovln_cli.sim import base

    monkeypatch.setitem(base.BACKENDS._entries, "mesh", FakeSim)


def test_episode_replay_with_video(tmp_path, fake_mesh, capsys):
    run = make_run(tmp_path / "run")
    out = tmp_path / "out"
    rc = main(
        [
            "replay",
            str(run),
            "--episode",
            "7",
            "--video",
            "--out",
            str(out),
            "--set",
            "replay.video_erp_height=64",
            "--set",
            "replay.erp_height=48",
            "--markers",
            "3",
        ]
    )
    assert rc == 0, capsys.readouterr().err
    for name in ("topdown.png", "strip.png", "case.png", "video.mp4"):
        assert (out / name).stat().st_size > 1000
    from panovln_cli.replay.video import count_frames

    assert count_frames(out / "video.mp4") == len(make_record()["positions"])
    assert str(out / "video.mp4") in capsys.readouterr().out


def test_episode_errors_exit_2(tmp_path, fake_mesh, capsys):
    run = make_run(tmp_path / "run", [make_record(scene="x/missing.glb")])
    assert main(["replay", str(run), "--episode", "7", "--out", str(tmp_path / "o")]) == 2
    assert "cannot load scene" in capsys.readouterr().err
    assert main(["replay", str(run), "--episode", "99"]) == 2
    assert "episode '99'" in capsys.readouterr().err
    old = make_run(tmp_path / "old", version="7.0.0")
    assert main(["replay", str(old), "--episode", "7"]) == 2
    assert "incompatible" in capsys.readouterr().err


def test_mode_conflicts(tmp_path, capsys):
    assert main(["replay"]) == 2
    assert "exactly one" in capsys.readouterr().err
    assert main(["replay", "--plot", "turns", "--trial", "x.jsonl"]) == 2
    assert main(["replay", "a", "b", "--episode", "1"]) == 2


def test_trial_and_plots(tmp_path, capsys):
    t = make_trial(tmp_path / "trial.jsonl")
    assert main(["replay", "--trial", str(t)]) == 0
    assert (tmp_path / "trial.png").stat().st_size > 10_000
    runs = make_plot_runs(tmp_path / "runs")
    out = tmp_path / "fig"
    assert main(["replay", "--plot", "horizon", *map(str, runs["horizon"]), "--out", str(out)]) == 0
    assert main(["replay", "--plot", "uncertainty", str(runs["horizon"][-1]), "--out", str(out)]) == 0
    assert main(["replay", "--plot", "data-scale", *map(str, runs["scale"]), "--out", str(out)]) == 0
    assert main(["replay", "--plot", "turns", *map(str, runs["stats"]), "--out", str(out)]) == 0
    for n in ("horizon", "uncertainty", "data-scale", "turns"):
        assert (out / f"{n}.png").is_file() and (out / f"{n}.csv").is_file()
    assert main(["replay", "--plot", "bogus", str(runs["horizon"][0])]) == 2


@pytest.mark.slow
def test_attention_cli_with_saved_checkpoints(tmp_path, capsys):
    import imageio.v3 as iio

    from panovln_cli.config import load_config
    from panovln_cli.policy.model import PanoVLNPolicy
    from panovln_cli.sim.base import AgentState

    ckpts = []
    for h in (4, 18):
        cfg = load_config("base/cpu", [f"policy.horizon={h}"]).config
        d = tmp_path / f"ckpt_h{h}"
        PanoVLNPolicy.from_config(cfg).save_pretrained(str(d))
        ckpts.append(str(d))
    iio.imwrite(
        tmp_path / "pano.png", FakeSim().render_erp(64, state=AgentState.from_heading([2, 0, 3], 0)).rgb
    )
    out = tmp_path / "att"
    rc = main(
        [
            "replay",
            "-c",
            "base/cpu",
            "--attention",
            ckpts[0],
            ckpts[1],  # the second checkpoint follows as an argument
            "--image",
            str(tmp_path / "pano.png"),
            "--instruction",
            "Go forward, then turn left.",
            "--out",
            str(out),
        ]
    )
    assert rc == 0, capsys.readouterr().err
    assert (out / "attention.png").stat().st_size > 10_000 and (out / "attention.csv").is_file()
    assert main(["replay", "--attention", ckpts[0], "--instruction", "x"]) == 2
    assert (
        main(
            [
                "replay",
                "--attention",
                ckpts[0],
                ckpts[1],
                "c3",
                "--image",
                str(tmp_path / "pano.png"),
                "--instruction",
                "x",
            ]
        )
        == 2
    )


def test_written_paths_are_printed_verbatim(tmp_path, fake_mesh, capsys):
    run = make_run(tmp_path / "run")
    out = tmp_path / ("[red]figures-for-the-paper-" * 4)  # markup-like and longer than 80 columns
    rc = main(["replay", str(run), "--episode", "7", "--out", str(out), "--set", "replay.erp_height=48"])
    assert rc == 0, capsys.readouterr().err
    printed = capsys.readouterr().out.splitlines()
    assert str(out / "topdown.png") in printed and str(out / "case.png") in printed


def test_html_report(tmp_path, fake_mesh, capsys):
    run = make_run(tmp_path / "run", [make_record("7"), make_record("8", seed=1)])
    rc = main(["replay", str(run), "--html", "--episodes", "1", "--set", "replay.erp_height=32", "--set", "replay.dpi=50"])
    assert rc == 0, capsys.readouterr().err
    captured = capsys.readouterr()
    index = run / "report" / "index.html"
    assert str(index) in captured.out and "2 episodes (1 rendered)" in captured.err
    assert (run / "report" / "ep" / "7" / "index.html").is_file()
    assert not (run / "report" / "ep" / "8").exists()


def test_html_report_bad_input_exit_2(tmp_path, fake_mesh, capsys):
    run = make_run(tmp_path / "run")
    assert main(["replay", str(run), "--html", "--episodes", "0"]) == 2
    err = capsys.readouterr().err
    assert "--episodes" in err and "failures" in err and not (run / "report").exists()
    assert main(["replay", str(tmp_path), "--html"]) == 2
    err = capsys.readouterr().err
    assert str(tmp_path / "meta.json") in err and "--out directory of a 'panovln eval' run" in err
    assert main(["replay", str(run), "--episode", "7", "--episodes", "3"]) == 2
    assert "--html" in capsys.readouterr().err
    assert main(["replay", str(run), str(run), "--html"]) == 2
    assert "one RUN" in capsys.readouterr().err
