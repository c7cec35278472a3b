"""With an RGB geometry encoder on, the robot sends (and the simulated robot renders) at the encoder's size."""

from __future__ import annotations

from panovln_cli.config import load_config
from panovln_cli.robot.client import send_width_for


def test_paper_default_sends_at_the_panovggt_input_width():
    assert send_width_for(load_config("base/default").config) == 1036  # the paper fuses PanoVGGT (1036x518)


def test_without_an_encoder_the_policy_erp_width():
    assert send_width_for(load_config("base/default", ["policy.geometry.encoder=none"]).config) == 960


def test_panovggt_raises_the_send_width_to_its_input():
    cfg = load_config("base/default", ["policy.geometry.encoder=panovggt", "policy.geometry.tiny=false",
                                     "policy.geometry.input_size=[1036,518]"]).config
    assert send_width_for(cfg) == 1036


def test_send_as_captured_stays_as_captured():
    cfg = load_config("base/default", ["policy.geometry.encoder=panovggt", "robot.send_width=null"]).config
    assert send_width_for(cfg) is None


def test_depth_encoder_keeps_the_width():  # the depth encoder reads the simulator's range, not RGB pixels
    cfg = load_config("base/default", ["policy.geometry.encoder=depth"]).config
    assert send_width_for(cfg) == 960
