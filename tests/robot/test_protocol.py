"""Wire protocol: JPEG coding/validation and the typed models (no pickle anywhere)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from panovln_cli.robot.protocol import (
    PlanRequest,
    ProtocolError,
    check_plan_response,
    decode_jpeg,
    encode_jpeg,
    jpeg_scale,
    parse_bool,
)


def test_jpeg_round_trip_keeps_rgb_order():
    img = np.zeros((16, 32, 3), np.uint8)
    img[..., 0] = 200  # red
    out = decode_jpeg(encode_jpeg(img, 95))
    assert out.shape == (16, 32, 3) and out.dtype == np.uint8
    assert out[..., 0].mean() > 190 and out[..., 2].mean() < 10


@pytest.mark.parametrize("data,status", [(b"", 400), (b"GIF89a....", 415), (b"\xff\xd8\xff\xe0" + bytes(50), 400)])
def test_bad_images(data, status):
    with pytest.raises(ProtocolError) as ei:
        decode_jpeg(data)
    assert ei.value.status == status


def test_aspect_ratio_enforced():
    with pytest.raises(ProtocolError, match="2 x height") as ei:
        decode_jpeg(encode_jpeg(np.zeros((30, 40, 3), np.uint8)))
    assert ei.value.status == 422
    assert decode_jpeg(encode_jpeg(np.zeros((31, 63, 3), np.uint8))).shape == (31, 63, 3)  # odd sizes ok


def test_jpeg_scale_is_the_largest_reduction_that_covers_the_need():
    assert jpeg_scale(960, 480, (256, 128)) == 2  # 480x240 covers 256x128; 240x120 would not
    assert jpeg_scale(960, 480, (128, 64)) == 4
    assert jpeg_scale(960, 480, (120, 60)) == 8
    assert jpeg_scale(960, 480, (1036, 518)) == 1  # an RGB geometry encoder wants more than is sent
    assert jpeg_scale(960, 480, None) == 1


def test_reduced_decode_is_the_shrunk_image():
    """A 1/2-scale decode, resized like the policy resizes, is the full decode resized, within a grey level
    (a camera-like panorama: smooth gradients, sensor noise and a few sharp edges)."""
    from panovln_cli.erp import resize

    yy, xx = np.mgrid[0:480, 0:960]
    base = np.stack([xx * 255 // 960, yy * 255 // 480, (xx + yy) % 256], -1).astype(float)
    base[100:300:, 200:260] = 30.0  # a dark door frame
    base = np.clip(base + np.random.default_rng(0).normal(0, 8, base.shape), 0, 255).astype(np.uint8)
    data = encode_jpeg(base, 90)
    half = decode_jpeg(data, scale=2)
    assert half.shape == (240, 480, 3)
    assert half[..., 0].mean() == pytest.approx(decode_jpeg(data)[..., 0].mean(), abs=1.0)  # RGB order kept
    full = resize(decode_jpeg(data), 256, 128).astype(float)
    assert np.abs(resize(half, 256, 128).astype(float) - full).mean() < 1.0
    odd = decode_jpeg(encode_jpeg(np.zeros((31, 63, 3), np.uint8)), scale=2)
    assert abs(odd.shape[0] - 15.5) <= 1 and abs(odd.shape[1] - 31.5) <= 1
    with pytest.raises(ValueError, match="1, 2, 4 or 8"):
        decode_jpeg(data, scale=3)


def test_request_model():
    r = PlanRequest(instruction="go", session="trial-1", reset=True, step=0)
    assert r.step == 0
    for bad in ({"step": -1}, {"session": "a b"}, {"instruction": " "}, {"extra": 1}):
        with pytest.raises(ValidationError):
            PlanRequest(**{"instruction": "go", "session": "s", "step": 0, **bad})
    assert parse_bool("TRUE") is True and parse_bool("0") is False
    with pytest.raises(ProtocolError):
        parse_bool("maybe")


def test_response_check():
    ok = {"actions": ["forward"] * 3, "uncertainty": [0.1] * 3, "execute": 2, "latency_s": 0.5, "model": "m",
          "session": "s"}
    assert check_plan_response(ok).execute == 2
    for bad in ({"execute": 4}, {"execute": 0}, {"uncertainty": [0.1]}, {"actions": ["jump"] * 3}):
        with pytest.raises((ValueError, ValidationError)):
            check_plan_response({**ok, **bad})


def test_no_pickle_anywhere_in_the_robot_package():
    import re

    src = Path(__file__).resolve().parents[2] / "src" / "panovln_cli" / "robot"
    unsafe = re.compile(r"\bimport (pickle|marshal|dill|cloudpickle)\b|\bpickle\.|torch\.load|np\.load|eval\(")
    files = list(src.glob("*.py"))
    assert len(files) >= 8
    for f in files:
        assert not unsafe.search(f.read_text()), f
