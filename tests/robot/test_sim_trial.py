"""CI: full simulated trials against a REAL server process on loopback (`panovln serve-robot
--server`), sync and async, checked through their DESIGN §4.4 logs and the real-world metrics."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
import urllib.request

import pytest

from panovln_cli.fileio import read_jsonl
from panovln_cli.metrics.realworld import load_trial

pytest.importorskip("embreex")

SERVER_START_TIMEOUT_S = 60


def _bench_args(root) -> list[str]:
    sets = [f"bench.synthetic_dir={root}", "bench.houses_train=1", "bench.houses_val_unseen=1",
            "bench.episodes_per_house=2", "bench.val_seen_per_house=0",
            # fast but realistic-shaped motion so the trial takes a few seconds
            "robot.sim_forward_speed=5.0", "robot.sim_turn_rate=10.0", "robot.request_timeout_s=30"]
    return ["-c", "base/cpu", *[a for s in sets for a in ("--set", s)]]


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    from panovln_cli.bench import load_episodes
    from panovln_cli.config import load_config

    root = tmp_path_factory.mktemp("synbench")
    args = _bench_args(root)
    cfg = load_config("base/cpu", [args[i + 1] for i in range(2, len(args), 2)]).config
    episodes, _ = load_episodes(cfg)  # builds the tiny benchmark once
    return args, episodes[0]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(bench, tmp_path_factory):
    args, episode = bench
    port = _free_port()
    log = open(tmp_path_factory.mktemp("srv") / "server.log", "w+")  # noqa: SIM115 - the server process writes it
    cmd = [sys.executable, "-m", "panovln_cli", "serve-robot", "--server", "--policy", "oracle", "--episode",
           str(episode.episode_id), "--port", str(port), *args]
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env={**os.environ, "NO_COLOR": "1"})
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + SERVER_START_TIMEOUT_S
        while True:
            if proc.poll() is not None:
                log.seek(0)
                pytest.fail(f"server exited with {proc.returncode}:\n{log.read()}")
            try:
                with urllib.request.urlopen(url + "/v1/health", timeout=2) as r:
                    health = json.loads(r.read())
                break
            except OSError:
                if time.monotonic() > deadline:
                    pytest.fail("server did not come up")
                time.sleep(0.2)
        assert health == {"status": "ok", "model": f"oracle@{episode.episode_id}"}
        yield url, proc
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
        log.close()


@pytest.mark.parametrize("mode", ["--sync", "--async"])
def test_full_simulated_trial_against_real_server(bench, server, tmp_path, mode, run_cli):
    args, episode = bench
    url, proc = server
    out = tmp_path / "trial"
    code = run_cli("serve-robot", "--sim", "--episode", str(episode.episode_id), "--server-url", url, mode,
                   "--setting", "Hallway", "--out", str(out), *args)
    assert code == 0
    assert proc.poll() is None  # the server keeps serving
    ev = list(read_jsonl(out / "TRIAL.jsonl"))
    assert ev[0]["event"] == "start" and ev[0]["setting"] == "Hallway"
    assert ev[0]["instruction"] == episode.instruction_text and ev[0]["mode"] == mode[2:]
    end = ev[-1]
    assert end["event"] == "end" and end["reason"] == "stop" and end["success"] is True and end["ne"] < 3.0
    kinds = [e["event"] for e in ev]
    n_req = kinds.count("request")
    assert n_req == kinds.count("response") >= 2
    steps = sum(e["executed"] for e in ev if e["event"] == "response")
    assert kinds.count("pose") >= steps - n_req  # one pose per executed motion (stops do not move)
    m = load_trial(out / "TRIAL.jsonl")
    assert m.Calls == n_req and m.Time > 0 and m.Speed > 0 and 0 < m.Wait < 100 and m.Latency > 0
    assert m.reason == "stop" and m.success is True and m.setting == "Hallway"
    assert (out / "config.resolved.yaml").exists() and (out / "meta.json").exists()


def test_sim_trial_against_no_server_is_a_server_error(bench, tmp_path, capsys, run_cli):
    """The CLI reports the client's typed error: a server error with the 'start the server' fix, exit 1."""
    args, episode = bench
    url = f"http://127.0.0.1:{_free_port()}"  # nothing listens there
    code = run_cli("serve-robot", "--sim", "--episode", str(episode.episode_id), "--server-url", url,
                   "--out", str(tmp_path / "trial"), *args)
    err = capsys.readouterr().err
    assert code == 1 and "server error" in err and "the trial was aborted" in err
    assert "start the policy server first" in err and url in err
