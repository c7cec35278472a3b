"""Walkability grid and geodesics: walls, radius, components, FMM accuracy, paths, sampling."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from sim_test_scenes import box, make_sim, open_room, room_parts, room_with_wall, scene_mesh, two_rooms

from panovln_cli.sim.navgrid import NavGrid


@pytest.fixture(scope="module")
def wall_sim():
    return make_sim(room_with_wall())


@pytest.fixture(scope="module")
def open_sim():
    return make_sim(open_room(10.0))


def test_grid_blocks_walls_and_keeps_the_radius(wall_sim):
    g = wall_sim.navgrid
    assert isinstance(g, NavGrid) and g.cell_m == 0.05 and g.floor_y == pytest.approx(0.0, abs=1e-6)
    assert not wall_sim.is_navigable([0.0, 0, -2])  # inside the wall
    assert not wall_sim.is_navigable([-0.1, 0, -2])  # within the agent radius of it
    assert wall_sim.is_navigable([-0.3, 0, -2]) and wall_sim.is_navigable([0, 0, 3])  # beside it / past its end
    assert not wall_sim.is_navigable([4.95, 0, 0])  # radius from the outer wall
    assert not wall_sim.is_navigable([20, 0, 0]) and not wall_sim.is_navigable([0, 3.0, 0])  # off grid / level
    assert not wall_sim.is_navigable([math.nan, 0, 0])
    # walkable area ≈ room minus the wall strip and the radius margins
    area = g.stats()["walkable_area_m2"]
    assert 9.7 * 9.7 - 7.5 * 0.3 - 0.5 < area < 9.8 * 9.8


def test_furniture_blocks_and_low_clutter_does_not():
    parts = room_parts(-3, -3, 3, 3) + [box([1, 0.05, 1], [1.5, 0.75, 0]),  # a table top at 0.75 m
                                        box([0.05, 0.7, 0.05], [1.5, 0.35, 1.5]),  # a thin post
                                        box([1, 0.1, 1], [-1.5, 0.05, 0])]  # a 10 cm mat
    sim = make_sim(scene_mesh(parts))
    assert not sim.is_navigable([1.5, 0, 0])  # under the table: no headroom
    assert not sim.is_navigable([1.5, 0, 1.5])  # the post (found by the obstacle slices)
    assert sim.is_navigable([-1.5, 0.1, 0])  # on the mat (a step below max_step_height)


def test_geodesic_equals_euclidean_in_open_space(open_sim):
    rng = np.random.default_rng(0)
    for _ in range(20):
        a, b = open_sim.sample_navigable_point(rng), open_sim.sample_navigable_point(rng)
        e = math.hypot(a[0] - b[0], a[2] - b[2])
        d = open_sim.geodesic_distance(a, b)
        assert d >= e - 1e-9
        if e > 1.0:
            assert d <= 1.01 * e


def test_geodesic_goes_around_a_wall(wall_sim):
    a, b = [-3, 0, -3], [3, 0, -3]
    d = wall_sim.geodesic_distance(a, b)
    # around the wall's end at (0, 2) keeping the 0.1 m radius: ≈ 2·|(-3,-3)->(-0.15,2.15)| + 0.3
    expect = 2 * math.hypot(2.85, 5.15) + 0.3
    assert d > 6.0 and d == pytest.approx(expect, rel=0.02)
    assert wall_sim.geodesic_distance(b, a) == pytest.approx(d, rel=0.01)
    # a list of goals: the nearest one
    assert wall_sim.geodesic_distance(a, [b, [-3, 0, -1]]) == pytest.approx(2.0, abs=0.01)
    rng = np.random.default_rng(1)
    for _ in range(20):
        p, q = wall_sim.sample_navigable_point(rng), wall_sim.sample_navigable_point(rng)
        assert wall_sim.geodesic_distance(p, q) >= math.hypot(p[0] - q[0], p[2] - q[2]) - 1e-9


def test_unreachable_and_invalid_points_give_inf():
    sim = make_sim(two_rooms())
    assert sim.geodesic_distance([-3, 0, 0], [3, 0, 0]) == math.inf
    assert sim.shortest_path([-3, 0, 0], [3, 0, 0]) == []
    assert sim.geodesic_distance([-3, 0, 0], [-2, 0, 1]) == pytest.approx(math.hypot(1, 1), rel=1e-3)
    assert sim.navgrid.n_components == 2
    for bad in ([50, 0, 0], [math.nan, 0, 0], [math.inf, 0, 0], [0, 0], "x", None, [-3, 5, 0]):
        assert sim.geodesic_distance([-3, 0, 0], bad) == math.inf
        assert sim.geodesic_distance(bad, [-3, 0, 0]) == math.inf


def test_points_near_the_walkable_area_snap_with_the_offset_added(open_sim):
    d = open_sim.geodesic_distance([0, 0, 0], [4.95, 0, 0])  # 0.1 m into the radius margin
    assert 4.95 - 1e-6 <= d <= 5.0


def test_shortest_path_waypoints(wall_sim):
    a, b = np.array([-3, 0, -3.0]), np.array([3, 0, -3.0])
    path = wall_sim.shortest_path(a, b)
    assert np.allclose(path[0], a) and np.allclose(path[-1], b) and len(path) >= 3
    g = wall_sim.navgrid
    for p, q in itertools.pairwise(path):
        assert g.segment_free(p, q)
    length = sum(math.hypot(q[0] - p[0], q[2] - p[2]) for p, q in itertools.pairwise(path))
    assert length == pytest.approx(wall_sim.geodesic_distance(a, b), rel=0.02)
    assert max(p[2] for p in path) > 2.0  # it goes round the end of the wall
    straight = wall_sim.shortest_path([-3, 0, -3], [-3, 0, 3])
    assert len(straight) == 2


def test_sampling_is_deterministic_for_a_seed(wall_sim):
    a = [wall_sim.sample_navigable_point(np.random.default_rng(7)) for _ in range(2)]
    b = [wall_sim.sample_navigable_point(np.random.default_rng(8))]
    assert np.array_equal(a[0], a[1]) and not np.array_equal(a[0], b[0])
    rng = np.random.default_rng(3)
    pts = [wall_sim.sample_navigable_point(rng) for _ in range(50)]
    assert all(wall_sim.is_navigable(p) for p in pts)
    rng2 = np.random.default_rng(3)
    assert all(np.array_equal(p, wall_sim.sample_navigable_point(rng2)) for p in pts)


def test_topdown_map(wall_sim):
    m = wall_sim.topdown_map()
    assert m.mask.dtype == bool and m.cell_m == 0.05 and m.mask.sum() == wall_sim.navgrid.walkable.sum()
    col, row = m.to_pixel([[-3, 0, -3]])[0]
    assert m.mask[int(row), int(col)]
    col, row = m.to_pixel([[0, 0, -3]])[0]
    assert not m.mask[int(row), int(col)] and m.extra["blocked"][int(row), int(col)]


def test_geodesic_fields_are_cached(wall_sim):
    g = wall_sim.navgrid
    goal = [2.5, 0, 1.5]
    f1 = g.geodesic_field(goal)
    f2 = g.geodesic_field(goal)
    assert f1 is f2 and not f1.flags.writeable


def test_grid_build_is_fast_for_a_20m_house():
    sim = make_sim(open_room(20.0))
    g = sim.navgrid
    assert g.shape[0] >= 400 and g.build_s < 5.0  # ~0.15 s on an idle core; generous for loaded CI


def test_each_floor_level_gets_its_own_grid():
    lower = room_parts(-3, -3, 3, 3, height=2.5)
    upper = [p.copy() for p in room_parts(-3, -3, 3, 3, height=2.5)]
    for p in upper:
        p.apply_translation([0, 3.0, 0])
    sim = make_sim(scene_mesh(lower + upper))
    assert sim.navgrid.floor_y == pytest.approx(0.0, abs=1e-3)  # the default level is the lowest floor
    assert sim.is_navigable([1, 3.0, 1]) and sim.is_navigable([1, 0, 1])
    assert sim.geodesic_distance([1, 0, 1], [1, 3.0, 1]) == math.inf  # no stairs between them
    assert sim.geodesic_distance([1, 3.0, 1], [-1, 3.0, 1]) == pytest.approx(2.0, rel=3e-3)
    sim.reset([0, 3.0, 0], [0, 0, 0, 1])
    assert sim.navgrid.floor_y == pytest.approx(3.0, abs=1e-3) and len(sim.mesh_stats()["grids"]) == 2


def _segment_free_reference(g, a, b, step=None):
    """The array formulation: ``n`` points by ``np.linspace``, all on walkable cells."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    n = max(2, math.ceil(math.hypot(b[0] - a[0], b[2] - a[2]) / (step or g.cell_m / 2)) + 1)
    t = np.linspace(0.0, 1.0, n)
    pts = np.stack([a[0] + t * (b[0] - a[0]), a[2] + t * (b[2] - a[2])], axis=1)
    return bool(g.walkable_points(pts).all())


def test_segment_free_equals_the_array_formulation(wall_sim):
    """Short segments are tested in plain floats: the same answers as the array path, on random
    segments of every length (many blocked, some leaving the grid) and on grazing ones."""
    g = wall_sim.navgrid
    rng = np.random.default_rng(3)
    lo = np.array([g.origin_xz[0], 0, g.origin_xz[1]])
    hi = lo + [g.shape[1] * g.cell_m, 0, g.shape[0] * g.cell_m]
    blocked = 0
    for k in range(4000):
        a = wall_sim.sample_navigable_point(rng) if k % 2 else rng.uniform(lo - 0.3, hi + 0.3)
        h = rng.uniform(-math.pi, math.pi)
        length = (0.25, 0.0, 1e-7, rng.uniform(0, 0.5), rng.uniform(0, 4.0))[k % 5]
        b = a + np.array([-math.sin(h), 0, -math.cos(h)]) * length
        ref = _segment_free_reference(g, a, b)
        assert g.segment_free(a, b) is ref, (a, b)
        assert g.segment_free(a, b, step=0.013) is _segment_free_reference(g, a, b, step=0.013)
        blocked += not ref
    assert 500 < blocked < 3500
    # along a cell boundary, where floor() of a rounding error decides
    x = g.origin_xz[0] + 40 * g.cell_m
    for z0 in np.linspace(-4, 4, 50):
        a, b = np.array([x, 0, z0]), np.array([x + 0.1, 0, z0 + 0.3])
        assert g.segment_free(a, b) is _segment_free_reference(g, a, b)


def test_forward_moves_equal_the_array_bisection(wall_sim):
    """try_move's collision bisection in plain floats stops where the array one did."""
    from panovln_cli.sim.mesh import MeshSimulator

    g = wall_sim.navgrid

    def reference(p, d, iters=12):
        lo_, hi_ = 0.0, 1.0
        for _ in range(iters):
            mid = 0.5 * (lo_ + hi_)
            if _segment_free_reference(g, p, p + mid * d):
                lo_ = mid
            else:
                hi_ = mid
        return lo_

    rng = np.random.default_rng(4)
    for _ in range(500):
        p = wall_sim.sample_navigable_point(rng)
        h = rng.uniform(-math.pi, math.pi)
        d = np.array([-math.sin(h), 0, -math.cos(h)]) * rng.uniform(0.05, 3.0)
        assert MeshSimulator._free_fraction(g, p, d) == reference(p, d)
