"""Attention cases on tiny same-architecture policies (random weights, eager attention)."""

import math

import numpy as np
import pytest
from replay_fakes import FakeSim, assert_not_blank, read_png

from panovln_cli.errors import ConfigError, DataError
from panovln_cli.replay.attention import AttentionMap
from panovln_cli.replay.attention_figure import attention_case, default_clause, heat_overlay, render_attention
from panovln_cli.sim.base import AgentState

INSTRUCTION = "Walk past the counter, then turn left into the hallway and stop at the bedroom door."


@pytest.fixture(scope="module")
def policies():
    pytest.importorskip("transformers")
    from panovln_cli.config import load_config
    from panovln_cli.policy.model import PanoVLNPolicy

    out = []
    for h, seed in ((4, 1), (18, 2)):
        cfg = load_config(
            "base/cpu", ["policy.attn_implementation=eager", f"policy.horizon={h}", f"policy.seed={seed}"]
        ).config
        out.append(PanoVLNPolicy.from_config(cfg))
    return out


def _pano(h=64):
    return FakeSim().render_erp(h, state=AgentState.from_heading([2, 0, 3], 0.4)).rgb


def test_attention_case_two_checkpoints(policies, tmp_path):
    import imageio.v3 as iio

    iio.imwrite(tmp_path / "pano.png", _pano())
    res = attention_case(
        ["short", "long"],
        tmp_path / "out",
        image=str(tmp_path / "pano.png"),
        instruction=INSTRUCTION,
        policies=policies,
    )
    maps = res["maps"]
    assert [len(m.actions) for m in maps] == [4, 18]
    for m in maps:
        assert m.heat.shape == (m.rows, m.cols) and m.heat.min() >= 0
        assert m.heat.sum() == pytest.approx(1.0) and 0 < m.image_share <= 1.0 + 1e-6
    assert not np.allclose(maps[0].heat, maps[1].heat)  # different checkpoints, different attention
    assert res["clause"] == "Walk past the counter"
    img = read_png(res["png"])
    assert_not_blank(img)
    red_text = (img[..., 0] > 180) & (img[..., 1] < 80) & (img[..., 2] < 80)
    assert red_text[int(0.8 * img.shape[0]) :].sum() > 30  # the highlighted clause under the panels
    lines = res["csv"].read_text().splitlines()
    assert lines[0] == "checkpoint,token_row,token_col,attention"
    assert len(lines) == 1 + sum(m.rows * m.cols for m in maps)


def test_attention_from_run_episode(policies, tmp_path, fake_backend):
    from replay_fakes import make_run

    run = make_run(tmp_path / "run", overrides=["sim.erp_height=64"])
    res = attention_case(["one"], tmp_path / "o", run=str(run), episode="7", step=12, policies=policies[:1])
    assert res["source"] == "episode 7 step 12" and res["png"].is_file()
    with pytest.raises(DataError, match="outside"):
        attention_case(["one"], tmp_path / "o", run=str(run), episode="7", step=999, policies=policies[:1])


def test_input_errors(tmp_path):
    with pytest.raises(ConfigError, match="--image"):
        attention_case(["x"], tmp_path, policies=[])
    with pytest.raises(ConfigError, match="--instruction"):
        import imageio.v3 as iio

        iio.imwrite(tmp_path / "p.png", _pano())
        attention_case(["x"], tmp_path, image=str(tmp_path / "p.png"), policies=[])
    import imageio.v3 as iio

    iio.imwrite(tmp_path / "sq.png", np.zeros((32, 32, 3), np.uint8))
    with pytest.raises(DataError, match="not a 2:1"):
        attention_case(["x"], tmp_path, image=str(tmp_path / "sq.png"), instruction="go", policies=[])


def test_overlay_band_and_sector_lines(tmp_path):
    heat = np.zeros((4, 8))
    heat[2, 4] = 1.0  # a hotspot just right of forward, lower half of the band
    m = AttentionMap(heat, 0.5, ["forward"], 4, 8, math.radians(70), math.radians(-70), [1], "x")
    over = heat_overlay(np.full((64, 128, 3), 128, np.uint8), m, width=256)
    assert over.shape == (128, 256, 3)
    assert over[2].mean() < 70  # the cropped pole cap is dimmed
    hot = over[70:90, 130:160].astype(int)
    assert (hot[..., 0] - hot[..., 2]).mean() > 60  # red (jet high) at the hotspot
    res = render_attention(tmp_path / "a.png", np.full((64, 128, 3), 128, np.uint8), [m], "go left")
    img = read_png(res["png"])
    white_cols = ((img > 245).all(axis=2)).sum(axis=0)
    assert white_cols.max() > 50  # dashed vertical sector lines


def test_default_clause():
    assert default_clause("Go up the stairs; then wait.") == "Go up the stairs"
    assert default_clause("walk ahead then left") == "walk ahead"
    assert default_clause("stop") == "stop"
