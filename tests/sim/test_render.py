"""Embree rendering: ERP orientation, range depth, misses, colour kinds, textures, threads."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_test_scenes import CEILING, box, colour_centroid, cube_room, make_sim, open_room, scene_mesh

from panovln_cli.sim.base import AgentState
from panovln_cli.sim.render import BACKGROUND, RayCaster, Renderer
from panovln_cli.sim.scene import load_scene_mesh

H = 96
W = 2 * H


@pytest.fixture(scope="module")
def cube_sim():
    return make_sim(cube_room())


def test_erp_orientation_left_ahead_behind_up(cube_sim):
    cube_sim.reset([0, 0, 0], [0, 0, 0, 1])  # heading 0: looking along -Z
    obs = cube_sim.render_erp(H)
    assert obs.rgb.shape == (H, W, 3) and obs.rgb.dtype == np.uint8 and obs.kind == "erp"
    red = colour_centroid(obs.rgb, 0)
    blue = colour_centroid(obs.rgb, 2)
    assert red is not None and abs(red[0] - W / 4) < 2  # left of the agent at column W/4
    assert blue is not None and abs(blue[0] - W / 2) < 2  # ahead at W/2
    # green is behind: split across the seam (both edges), nowhere near the middle
    c = obs.rgb.astype(int)
    green = (c[..., 1] > 80) & (c[..., 0] < 30) & (c[..., 2] < 30)
    cols = np.nonzero(green.any(axis=0))[0]
    assert green[:, :3].any() and green[:, -3:].any() and np.all((cols < W / 8) | (cols > 7 * W / 8))
    # row 0 is straight up: the ceiling, lit from above and seen from below
    assert np.all(obs.rgb[0] == obs.rgb[0, 0]) and obs.rgb[0, 0].mean() > 0.4 * np.mean(CEILING)
    assert obs.depth[0].min() == pytest.approx(2.5 - 1.25, abs=1e-3)  # ceiling 1.25 m above the camera
    # bottom row: the floor 1.25 m below
    assert obs.depth[-1].max() == pytest.approx(1.25, abs=2e-3)


def test_turning_moves_content_by_the_heading(cube_sim):
    cube_sim.set_state(AgentState.from_heading([0, 0, 0], math.pi / 2))  # turned left 90°: faces -X
    rgb = cube_sim.render_erp(H).rgb
    red, blue = colour_centroid(rgb, 0), colour_centroid(rgb, 2)
    assert abs(red[0] - W / 2) < 2  # the red cube is now ahead
    assert abs(blue[0] - 3 * W / 4) < 2  # and the blue one to the right


def test_depth_is_range_to_a_known_wall():
    sim = make_sim(open_room(10.0))  # walls' inner faces at ±5
    sim.reset([1.0, 0, 0], [0, 0, 0, 1])
    obs = sim.render_erp(H)
    row = H // 2 - 1  # latitude +π/H/2: almost horizontal
    lat = (0.5 - (row + 0.5) / H) * math.pi
    for col in (W // 2, W // 2 + W // 12):  # ahead, and 30°+ to the right: range, not planar
        lon = ((col + 0.5) / W - 0.5) * 2 * math.pi
        expect = 5.0 / (math.cos(lon) * math.cos(lat))  # wall at z = -5
        assert obs.depth[row, col] == pytest.approx(expect, rel=1e-4)
    assert obs.depth.dtype == np.float32 and np.isfinite(obs.depth).all()


def test_misses_are_inf_and_background():
    sim = make_sim(scene_mesh([box([1, 1, 1], [0, 1.25, -3], (0, 0, 255))]))
    sim.reset([0, 0, 0], [0, 0, 0, 1])
    obs = sim.render_erp(H)
    assert np.isinf(obs.depth[:, 0]).all() and np.all(obs.rgb[:, 0] == BACKGROUND)
    assert obs.depth[H // 2, W // 2] == pytest.approx(2.5, rel=1e-3)
    assert obs.rgb[H // 2, W // 2, 2] > 100


def test_perspective_matches_erp_centre(cube_sim):
    cube_sim.set_state(AgentState.from_heading([0, 0, 0], 0.0))
    p = cube_sim.render_perspective(90.0, 64, 48)
    assert p.kind == "perspective" and p.rgb.shape == (48, 64, 3) and p.hfov_deg == 90.0
    assert p.depth[24, 32] == pytest.approx(2.5, abs=0.01)  # blue cube front face 2.5 m ahead
    assert p.rgb[24, 32, 2] > 100 and p.rgb[24, 32, 0] < 30
    # range, not planar depth: the wall 5 m ahead seen 40° off-axis is 5/cos(40°) away
    x = (60 + 0.5 - 32) / 32  # pixel column 60: tan of its angle
    assert p.depth[24, 60] == pytest.approx(5.0 * math.sqrt(1 + x * x + ((24.5 - 24) / 32) ** 2), rel=1e-3)
    e = cube_sim.render_erp(H, depth=False)
    assert e.depth is None


def test_threads_give_identical_images():
    mesh = cube_room()
    one = Renderer(mesh, RayCaster(mesh.vertices, mesh.faces, threads=1))
    two = Renderer(mesh, RayCaster(mesh.vertices, mesh.faces, threads=2, min_chunk=64))
    a = one.render_erp([0.3, 1.25, 0.2], 0.4, H)
    b = two.render_erp([0.3, 1.25, 0.2], 0.4, H)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_vertex_colours_are_interpolated():
    import trimesh

    quad = trimesh.Trimesh(vertices=[[-2, -1, -2], [2, -1, -2], [2, 3, -2], [-2, 3, -2]],
                           faces=[[0, 1, 2], [0, 2, 3]], process=False,
                           vertex_colors=[[255, 0, 0, 255], [0, 0, 255, 255], [0, 0, 255, 255], [255, 0, 0, 255]])
    mesh = scene_mesh([quad])
    assert mesh.has_vertex_colors
    rgb, _ = Renderer(mesh, RayCaster(mesh.vertices, mesh.faces)).render_perspective([0, 1, 0], 0.0, 90, 64, 64)
    left, mid, right = rgb[32, 4].astype(int), rgb[32, 32].astype(int), rgb[32, 60].astype(int)
    assert left[0] > left[2] and right[2] > right[0]  # red on the left, blue on the right
    assert abs(mid[0] - mid[2]) < 20  # a blend in the middle


def test_textured_glb_colours(tmp_path):
    import trimesh
    from PIL import Image

    tex = np.zeros((8, 8, 3), np.uint8)
    tex[:, :4] = (255, 0, 0)  # left half of the texture red
    tex[:, 4:] = (0, 255, 0)  # right half green
    tex[:4, :, 2] = 255  # top half gets blue added (magenta / cyan)
    quad = trimesh.Trimesh(vertices=[[-2, -1, -2], [2, -1, -2], [2, 3, -2], [-2, 3, -2]],
                           faces=[[0, 1, 2], [0, 2, 3]], process=False)
    quad.visual = trimesh.visual.TextureVisuals(uv=[[0, 0], [1, 0], [1, 1], [0, 1]], image=Image.fromarray(tex))
    path = tmp_path / "tex.glb"
    trimesh.Scene([quad]).export(str(path))
    mesh = load_scene_mesh(str(path))
    assert mesh.has_textures and mesh.stats()["textured_faces"] == 2
    sim = make_sim(mesh)
    sim.reset([0, 0, 0], [0, 0, 0, 1])
    rgb = sim.render_perspective(90.0, 64, 64).rgb  # camera at y=1.25; the quad spans x, y in [-2,2]x[-1,3]
    def px(u, v):
        return rgb[v, u].astype(int)
    top_left, top_right = px(8, 10), px(56, 10)
    bottom_left, bottom_right = px(8, 60), px(56, 60)
    assert top_left[0] > 100 and top_left[2] > 100 and top_left[1] < 30  # magenta
    assert top_right[1] > 100 and top_right[2] > 100 and top_right[0] < 30  # cyan
    assert bottom_left[0] > 100 and bottom_left[1] < 30 and bottom_left[2] < 30  # red
    assert bottom_right[1] > 100 and bottom_right[0] < 30 and bottom_right[2] < 30  # green


def test_glb_roundtrip_keeps_face_colours(tmp_path):
    import trimesh

    parts = [box([1, 1, 1], [0, 1.25, -3], (0, 0, 255)), box([20, 0.1, 20], [0, -0.05, 0])]
    path = tmp_path / "s.glb"
    trimesh.Scene(parts).export(str(path))
    loaded = load_scene_mesh(str(path))
    assert loaded.n_faces == 24
    assert (loaded.corner_colors.reshape(-1, 3) == (0, 0, 255)).all(axis=1).any()


def test_cosine_sampling_matches_full_sampling_near_the_equator(cube_sim):
    from panovln_cli.sim.render import cosine_erp_rays

    dirs, index = cosine_erp_rays(W, H)
    assert len(dirs) < 0.7 * W * H and index.max() == len(dirs) - 1
    cube_sim.set_state(AgentState.from_heading([0.2, 0, -0.1], 0.3))
    r = cube_sim._need().renderer
    full = r.render_erp([0.2, 1.25, -0.1], 0.3, H)
    cos = r.render_erp([0.2, 1.25, -0.1], 0.3, H, sampling="cosine")
    band = slice(H // 2 - 3, H // 2 + 3)  # ceil(W·cos(lat)) == W there: the very same rays
    assert np.array_equal(full[0][band], cos[0][band]) and np.allclose(full[1][band], cos[1][band])
    assert np.mean(np.all(full[0] == cos[0], axis=-1)) > 0.95  # elsewhere it differs only at edges
    assert abs(colour_centroid(cos[0], 0)[0] - colour_centroid(full[0], 0)[0]) < 1.0
    with pytest.raises(ValueError):
        r.render_erp([0, 1.25, 0], 0.0, H, sampling="bogus")
    sim = make_sim(cube_room(), erp_sampling="cosine")
    sim.reset([0, 0, 0], [0, 0, 0, 1])
    assert sim.render_erp(H).rgb.shape == (H, W, 3)


def _reference_erp(sim, pos, heading, h):
    """The image of the general path: every hit's distance, barycentrics and face through shade()."""
    from panovln_cli.erp import erp_ray_directions

    r = sim._scene.renderer
    a = erp_ray_directions(2 * h, h).reshape(-1, 3)  # agent frame, float32
    c, s = math.cos(heading), math.sin(heading)  # yaw_matrix(heading) @ a, as the renderer rounds it
    d = np.stack([a[:, 0] * c + a[:, 2] * s, a[:, 1], a[:, 2] * c - a[:, 0] * s], axis=1)
    cam = np.asarray(pos, np.float64) + [0, sim.cfg.camera_height_m, 0]
    t, prim, u, v = sim._scene.caster.cast(np.broadcast_to(cam, d.shape), d)
    rgb = np.empty((len(prim), 3), np.uint8)
    r.shade(prim, u, v, rgb)
    return rgb.reshape(h, 2 * h, 3), t.reshape(h, 2 * h)


@pytest.mark.parametrize("threads", [1, 3])
def test_face_id_only_images_equal_the_shaded_path(threads):
    """Images without depth of face-coloured meshes come from face ids alone: the same pixels as
    with depth and as the general cast + shade path, misses included."""
    sim = make_sim(cube_room(), threads=threads)
    rng = np.random.default_rng(5)
    for pos, heading in [([0, 0, 0], 0.0), ([1.3, 0, -0.7], 2.1), ([-4.9, 0, 4.9], -1.0)] + [
            ([rng.uniform(-4, 4), 0, rng.uniform(-4, 4)], rng.uniform(-math.pi, math.pi)) for _ in range(3)]:
        for h in (H, 17):
            no_depth = sim.render_erp_at(pos, heading, h, depth=False)
            with_depth = sim.render_erp_at(pos, heading, h, depth=True)
            assert no_depth.depth is None
            assert np.array_equal(no_depth.rgb, with_depth.rgb)
            rgb, t = _reference_erp(sim, pos, heading, h)
            assert np.array_equal(no_depth.rgb, rgb)
            assert np.array_equal(with_depth.depth, t)
    sim.set_state(AgentState.from_heading([0, 0, 0], 0.4))
    assert np.array_equal(sim.render_perspective(90, 40, 30, depth=False).rgb,
                          sim.render_perspective(90, 40, 30, depth=True).rgb)
    # looking out of an open box: misses are the background either way
    out = make_sim(scene_mesh([box([1, 1, 1], [0, 0.5, -3])]))
    a = out.render_erp_at([0, 0, 0], 0.0, 24, depth=False).rgb
    assert np.array_equal(a, out.render_erp_at([0, 0, 0], 0.0, 24, depth=True).rgb)
    assert np.array_equal(a, _reference_erp(out, [0, 0, 0], 0.0, 24)[0]) and (a == BACKGROUND).all(axis=-1).any()
