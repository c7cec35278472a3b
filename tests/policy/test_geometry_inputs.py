"""The geometry encoder's inputs: its size, the current panorama's render size, the encoder's input image."""

from __future__ import annotations

import numpy as np

from panovln_cli.policy import geometry_inputs as GI
from panovln_cli.policy import inputs as PI


def _erp(w, h, seed=0):
    return np.random.default_rng(seed).integers(0, 255, (h, w, 3), dtype=np.uint8)


def test_current_render_size_follows_the_geometry_encoder():
    """Issue 16 item 16 (Appendix A: geometry-encoder input 1036x518, current ERP 960x480): with an
    RGB encoder on, the current panorama is rendered at the encoder's size and the VLM image is
    downsized from it; the encoder takes the render as is (no 960x480 -> 1036x518 upsampling)."""
    from panovln_cli.config import load_config
    from panovln_cli.config.sections.policy import CURRENT_ERP_SIZE, GEOMETRY_INPUT_SIZE

    assert (GEOMETRY_INPUT_SIZE, CURRENT_ERP_SIZE) == ((1036, 518), (960, 480))
    paper = load_config("base/default").config
    pc = paper.policy
    assert GI.current_render_size(pc) == (1036, 518)
    assert GI.render_height(paper.sim.erp_height, GI.current_render_size(pc)) == 518
    off = pc.model_copy(update={"geometry": pc.geometry.model_copy(update={"encoder": "none"})})
    depth = pc.model_copy(update={"geometry": pc.geometry.model_copy(update={"encoder": "depth"})})
    persp = pc.model_copy(update={"observation": "perspective"})
    assert GI.current_render_size(off) is GI.current_render_size(depth) is GI.current_render_size(persp) is None
    assert GI.render_height(480, None) == 480
    da2 = pc.model_copy(update={"geometry": pc.geometry.model_copy(update={"encoder": "da2"})})
    assert GI.current_render_size(da2) == GI.geometry_input_size(da2.geometry) == (1092, 546)
    dap = pc.model_copy(update={"geometry": pc.geometry.model_copy(update={"encoder": "dap",
                                                                           "input_size": (1030, 515)})})
    assert GI.geometry_input_size(dap.geometry) == (1024, 512)
    cpu = load_config("base/cpu").config  # tiny encoder 252x126 below the 256x128 current ERP: unchanged
    assert GI.current_render_size(cpu.policy) == (256, 128)
    assert GI.render_height(cpu.sim.erp_height, GI.current_render_size(cpu.policy)) == cpu.sim.erp_height == 240
    # a render at the encoder's size goes to the encoder untouched; the VLM image is downsized from it
    render = _erp(1036, 518, 3)
    assert np.array_equal(GI.geometry_image(render, pc.geometry), render)
    assert PI.prepare_image(render, pc, current=True).shape == (374, 960, 3)
    assert GI.geometry_image(_erp(960, 480, 3), pc.geometry).shape == (518, 1036, 3)


def test_da2_is_fed_within_its_inference_pixel_range():
    for size in ((1036, 518), (960, 480), (1092, 546), (2048, 1024), (1120, 560), (252, 126)):
        w, h = GI.da2_input_size(size)
        assert GI.DA2_MIN_PIXELS <= w * h <= GI.DA2_MAX_PIXELS and w == 2 * h and h % 14 == 0, size
    assert GI.da2_input_size((1036, 518)) == (1092, 546)  # DA-2's own sphere size
    from panovln_cli.policy.geometry import DA2_CONFIG

    assert DA2_CONFIG["inference"] == {"min_pixels": GI.DA2_MIN_PIXELS, "max_pixels": GI.DA2_MAX_PIXELS}
