import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from panovln_cli.errors import ConfigError
from panovln_cli.training.launch import LaunchSpec, needs_launch, torchrun_command


def test_torchrun_two_ranks_agree(tmp_path):
    worker = Path(__file__).with_name("ddp_toy_worker.py")
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc-per-node=2", str(worker),
           str(tmp_path)]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stderr[-3000:]
    r0 = json.loads((tmp_path / "rank0.json").read_text())
    r1 = json.loads((tmp_path / "rank1.json").read_text())
    assert r0["world"] == r1["world"] == 2 and r0["steps"] == r1["steps"] == 2
    assert r0["params"] == r1["params"]
    assert r0["losses"] == r1["losses"]  # logged losses are all-reduced means
    recs = [json.loads(line) for line in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    start = recs[0]
    assert start["world_size"] == 2 and start["effective_batch"] == 16 and start["grad_accum"] == 2


def test_launch_command_single_and_multi_node():
    cmd = torchrun_command(LaunchSpec(nproc_per_node=4), ["-c", "smoke/train-tiny"])
    assert cmd[1:4] == ["-m", "torch.distributed.run", "--nproc-per-node=4"] and "--standalone" in cmd
    assert cmd[-5:] == ["-m", "panovln_cli", "train", "-c", "smoke/train-tiny"]
    multi = torchrun_command(LaunchSpec(8, nnodes=2, node_rank=1, rdzv_endpoint="node0:29500"), [])
    assert "--nnodes=2" in multi and "--node-rank=1" in multi and "--rdzv-endpoint=node0:29500" in multi
    assert "--standalone" not in multi
    with pytest.raises(ConfigError):
        torchrun_command(LaunchSpec(8, nnodes=2, node_rank=0), [])
    with pytest.raises(ConfigError):
        torchrun_command(LaunchSpec(8, nnodes=2, node_rank=2, rdzv_endpoint="x:1"), [])


def test_needs_launch(monkeypatch):
    monkeypatch.delenv("LOCAL_RANK", raising=False)
    assert needs_launch(LaunchSpec(2)) and not needs_launch(LaunchSpec(1)) and not needs_launch(None)
    monkeypatch.setenv("LOCAL_RANK", "0")
    monkeypatch.setenv("WORLD_SIZE", "2")
    assert not needs_launch(LaunchSpec(2))  # already a torchrun worker
