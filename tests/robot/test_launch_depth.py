"""A policy that reads the simulator's depth cannot be served to an RGB robot: refused before serving."""

import pytest

from panovln_cli.config import load_config
from panovln_cli.errors import ConfigError
from panovln_cli.robot.launch import build_server_policy


def test_depth_geometry_policy_is_refused_by_the_robot_server():
    cfg = load_config("base/cpu", ["policy.geometry.encoder=depth", "policy.geometry.input_size=[256,128]",
                                   "policy.geometry.fusion_hidden=16"]).config
    with pytest.raises(ConfigError, match="RGB camera"):
        build_server_policy(cfg)
