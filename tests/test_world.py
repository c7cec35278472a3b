"""``distributed.world()``: the one reader of torchrun / SLURM rank variables (eval and training)."""

from __future__ import annotations

import pytest

from panovln_cli.distributed import WORLD_VARS, World, under_torchrun, world
from panovln_cli.errors import ConfigError


@pytest.mark.parametrize("env, expected", [
    ({}, World(0, 1, 0, "local")),
    ({"RANK": "2", "WORLD_SIZE": "4"}, World(2, 4, 0, "torchrun")),
    ({"RANK": "5", "WORLD_SIZE": "8", "LOCAL_RANK": "1"}, World(5, 8, 1, "torchrun")),
    ({"SLURM_PROCID": "1", "SLURM_NTASKS": "3"}, World(1, 3, 0, "slurm")),
    ({"SLURM_PROCID": "3", "SLURM_NTASKS": "4", "SLURM_LOCALID": "1"}, World(3, 4, 1, "slurm")),
    # srun torchrun ...: torchrun's worker variables win over the per-node launcher's SLURM ones
    ({"SLURM_PROCID": "1", "SLURM_NTASKS": "2", "RANK": "6", "WORLD_SIZE": "8", "LOCAL_RANK": "2"},
     World(6, 8, 2, "torchrun")),
    ({"RANK": "1"}, World(0, 1, 0, "local")),  # half a launcher's variables: not under that launcher
    ({"WORLD_SIZE": "2", "LOCAL_RANK": "0"}, World(0, 1, 0, "local")),
    ({"SLURM_PROCID": "0"}, World(0, 1, 0, "local")),
])
def test_world_from_env(env, expected):
    assert world(env) == expected
    assert world(env).is_main == (expected.rank == 0)


def test_training_honours_torchrun_only():
    from panovln_cli.training.distributed import TRAIN_LAUNCHERS

    env = {"SLURM_PROCID": "1", "SLURM_NTASKS": "2"}
    assert world(env, launchers=TRAIN_LAUNCHERS) == World()
    assert world({**env, "RANK": "1", "WORLD_SIZE": "2"}, launchers=TRAIN_LAUNCHERS).launcher == "torchrun"


@pytest.mark.parametrize("env", [
    {"RANK": "5", "WORLD_SIZE": "4"}, {"RANK": "-1", "WORLD_SIZE": "4"}, {"RANK": "0", "WORLD_SIZE": "0"},
    {"RANK": "x", "WORLD_SIZE": "4"}, {"SLURM_PROCID": "0", "SLURM_NTASKS": "two"},
    {"RANK": "0", "WORLD_SIZE": "2", "LOCAL_RANK": "?"},
])
def test_bad_env_is_a_config_error(env):
    with pytest.raises(ConfigError):
        world(env)


def test_process_env_is_the_default(monkeypatch):
    for k in WORLD_VARS:
        monkeypatch.delenv(k, raising=False)
    assert world() == World() and not under_torchrun()
    monkeypatch.setenv("RANK", "1")
    monkeypatch.setenv("WORLD_SIZE", "2")
    monkeypatch.setenv("LOCAL_RANK", "1")
    assert world() == World(1, 2, 1, "torchrun") and under_torchrun()

    from panovln_cli.evaluation.distributed import detect_world
    from panovln_cli.training.distributed import env_world

    assert detect_world() == (1, 2, "torchrun") and env_world() == (1, 2, 1)  # both go through world()
