"""MeshSimulator: scenes, actions (collision, sliding, exact turns), poses, registry."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from sim_test_scenes import box, make_sim, open_room, room_parts, room_with_doorway, room_with_wall

from panovln_cli.actions import FORWARD, LEFT, RIGHT, STOP
from panovln_cli.config.sections.sim import SimConfig
from panovln_cli.errors import DataError, SimulatorError
from panovln_cli.sim.base import AgentState, Simulator, make_simulator
from panovln_cli.sim.mesh import MeshSimulator, default_floor_y


@pytest.fixture(scope="module")
def wall_sim():
    return make_sim(room_with_wall())


def test_protocol_and_registry(tmp_path):
    import trimesh

    trimesh.Scene(room_parts(-2, -2, 2, 2)).export(str(tmp_path / "room.glb"))
    sim = make_simulator(SimConfig(scenes_dir=str(tmp_path)))
    assert isinstance(sim, MeshSimulator) and isinstance(sim, Simulator) and sim.name == "mesh"
    sim.load_scene("room.glb")
    assert sim.scene_id == "room.glb" and sim.mesh_stats()["triangles"] == 72
    t0 = time.perf_counter()
    sim.load_scene(str(tmp_path / "room.glb"))  # absolute path, same file: served from the cache
    assert time.perf_counter() - t0 < 0.01
    with pytest.raises(DataError, match="not found"):
        sim.load_scene("missing.glb")
    sim.close()


def test_state_before_reset_is_an_error():
    sim = make_sim(open_room(4))
    with pytest.raises(SimulatorError):
        sim.get_state()
    with pytest.raises(SimulatorError):
        MeshSimulator(SimConfig()).render_erp(8)


def test_turning_is_exactly_15_degrees(wall_sim):
    wall_sim.reset([-3, 0, -3], [0, 0, 0, 1])
    h0 = wall_sim.get_state().heading
    for k in range(1, 25):
        r = wall_sim.step(LEFT)
        assert math.remainder(r.state.heading - h0 - math.radians(15) * k, 2 * math.pi) == pytest.approx(0, abs=1e-9)
        assert not r.collided and np.allclose(r.state.position, [-3, 0, -3])
    r = wall_sim.step(RIGHT)
    assert math.remainder(r.state.heading - h0 + math.radians(15), 2 * math.pi) == pytest.approx(0, abs=1e-9)
    r = wall_sim.step(STOP)
    assert r.stopped and not r.collided


def test_a_recorded_state_set_back_continues_bit_exactly(wall_sim):
    """Batched evaluation puts the shared simulator back into each episode's last state between its
    steps; the episode must go on exactly as if it had never left (quaternion -> heading is not exact)."""
    def walk(detour: bool):
        wall_sim.reset([-3, 0, -3], [0, 0, 0, 1])
        out = []
        for a in [LEFT, LEFT, FORWARD, RIGHT, FORWARD, LEFT, LEFT, LEFT, FORWARD] * 3:
            st = wall_sim.step(a).state
            if detour:
                wall_sim.set_state(AgentState.from_heading([3, 0, 3], 1.0))  # another episode's turn
                wall_sim.set_state(st)
            out.append((st.position.tobytes(), st.rotation.tobytes()))
        return out, st

    ref, last = walk(False)
    assert walk(True)[0] == ref
    rebuilt = AgentState(last.position, last.rotation)  # from a record's quaternion: heading within 1e-12
    assert rebuilt.heading == pytest.approx(last.heading, abs=1e-12) and rebuilt == last


def test_forward_moves_a_quarter_metre_along_the_heading(wall_sim):
    wall_sim.set_state(AgentState.from_heading([-3, 0, 0], math.pi / 2))  # faces -X
    r = wall_sim.step(FORWARD)
    assert np.allclose(r.state.position, [-3.25, 0, 0], atol=1e-6) and not r.collided


def test_no_walking_through_walls(wall_sim):
    wall_sim.set_state(AgentState.from_heading([-2, 0, -2], -math.pi / 2))  # faces +X, the wall at x=0
    hits = 0
    for _ in range(30):
        r = wall_sim.step(FORWARD)
        x = r.state.position[0]
        assert x <= -0.05 - 0.1 + 1e-6  # never inside the wall's face minus the agent radius
        hits += r.collided
    assert hits >= 20 and r.collided
    assert r.state.position[0] > -0.3  # it did get to the wall


def test_sliding_along_a_wall_at_an_angle(wall_sim):
    wall_sim.set_state(AgentState.from_heading([-0.5, 0, -2], -math.pi / 4))  # 45° into the wall, towards -Z
    zs = []
    for _ in range(6):
        r = wall_sim.step(FORWARD)
        zs.append(r.state.position[2])
        assert r.state.position[0] <= -0.15 + 1e-6
    assert r.collided
    steps = -np.diff(zs[1:])  # once in contact it slides by the tangential part: 0.25·cos 45°
    assert np.all(steps > 0.15) and np.allclose(steps, 0.25 * math.cos(math.pi / 4), atol=0.02)


def test_no_sliding_when_disabled():
    sim = make_sim(room_with_wall(), allow_sliding=False)
    sim.reset([-0.5, 0, -2], AgentState.from_heading([0, 0, 0], -math.pi / 4).rotation)
    positions = [sim.step(FORWARD).state.position for _ in range(5)]
    assert np.allclose(positions[-1], positions[-2]) and sim.step(FORWARD).collided


def test_walk_through_a_doorway():
    sim = make_sim(room_with_doorway(door_w=1.0))
    sim.reset([-2, 0, 0], AgentState.from_heading([0, 0, 0], -math.pi / 2).rotation)  # faces +X through the door
    for _ in range(16):
        r = sim.step(FORWARD)
        assert not r.collided
    assert r.state.position[0] == pytest.approx(2.0, abs=1e-6)


def test_render_for_an_explicit_state_and_camera_height(wall_sim):
    wall_sim.reset([-3, 0, -3], [0, 0, 0, 1])
    a = wall_sim.render_erp(16, state=AgentState.from_heading([2, 0, 2], 0.3))
    b = wall_sim.render_erp_at([2, 0, 2], 0.3, 16)
    assert np.array_equal(a.rgb, b.rgb) and np.array_equal(a.depth, b.depth)
    assert np.allclose(wall_sim.get_state().position, [-3, 0, -3])  # the agent did not move
    # camera 1.25 m above the floor: straight down (last row) sees the floor 1.25 m away
    assert float(a.depth[-1].mean()) == pytest.approx(1.25, abs=0.01)


def test_raycast_and_default_floor():
    mesh = open_room(6)
    sim = make_sim(mesh)
    t, face = sim.raycast([[0, 1, 0], [0, 1, 0]], [[0, -1, 0], [1, 0, 0]])
    assert t[0] == pytest.approx(1.0, abs=1e-5) and t[1] == pytest.approx(3.0, abs=1e-5) and (face >= 0).all()
    t, face = sim.raycast([[0, 1, 0]], [[0, -1, 0]], max_dist=0.5)
    assert np.isinf(t[0]) and face[0] == -1
    assert default_floor_y(mesh) == pytest.approx(0.0, abs=1e-6)


def test_step_height_follows_a_low_platform():
    from sim_test_scenes import scene_mesh

    sim = make_sim(scene_mesh(room_parts(-3, -3, 3, 3) + [box([2, 0.1, 6], [2, 0.05, 0])]))
    sim.reset([-0.5, 0, 0], AgentState.from_heading([0, 0, 0], -math.pi / 2).rotation)
    for _ in range(8):
        r = sim.step(FORWARD)
    assert r.state.position[1] == pytest.approx(0.1, abs=1e-4)  # stepped up 10 cm (< max step 0.2)


def test_an_agent_placed_off_the_walkable_area_can_step_back_on():
    sim = make_sim(room_with_wall())
    sim.reset([-0.12, 0, -2], AgentState.from_heading([0, 0, 0], math.pi / 2).rotation)  # in the wall margin
    assert not sim.is_navigable([-0.12, 0, -2])
    r = sim.step(FORWARD)  # facing -X, away from the wall
    assert sim.is_navigable(r.state.position) and not r.collided
    sim.reset([-0.12, 0, -2], AgentState.from_heading([0, 0, 0], -math.pi / 2).rotation)  # facing the wall
    r = sim.step(FORWARD)
    assert r.collided and sim.is_navigable(r.state.position)  # snapped out of the margin


def test_defaults_are_the_vln_ce_numbers():
    from panovln_cli.config.sections import sim as sim_section

    cfg = SimConfig()
    assert (cfg.forward_step_m, cfg.turn_angle_deg) == (0.25, 15.0) == (sim_section.FORWARD_STEP_M,
                                                                         sim_section.TURN_ANGLE_DEG)
    assert (cfg.agent_radius_m, cfg.agent_height_m, cfg.camera_height_m) == (0.1, 1.5, 1.25)
    assert cfg.allow_sliding and cfg.grid_cell_m == 0.05 and cfg.backend == "mesh"


def test_mp3d_style_z_up_glb_is_rotated_like_habitat(tmp_path):
    import trimesh

    from panovln_cli.sim.scene import resolve_up_axis

    scene = trimesh.Scene(room_parts(-2, -3, 2, 1))
    # habitat's MP3D .glb are stored Z-up: world (x, y, z) = file (x, z, -y)
    to_file = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1.0]])
    scene.apply_transform(to_file)
    path = tmp_path / "mp3d" / "X" / "X.glb"
    path.parent.mkdir(parents=True)
    scene.export(str(path))
    assert resolve_up_axis(str(path)) == "z" and resolve_up_axis(str(tmp_path / "house.glb")) == "y"
    assert resolve_up_axis(str(path), "y") == "y"
    sim = MeshSimulator(SimConfig(scenes_dir=str(tmp_path)))
    sim.load_scene("mp3d/X/X.glb")
    lo, hi = sim.mesh_stats()["bounds"]
    assert lo[1] == pytest.approx(-0.1, abs=1e-4) and hi[2] == pytest.approx(1.1, abs=1e-4)  # Y up again
    assert sim.is_navigable([0, 0, -2.5]) and not sim.is_navigable([0, 0, 2.0])
    assert sim.geodesic_distance([-1, 0, -2], [1, 0, 0]) == pytest.approx(math.hypot(2, 2), rel=3e-3)
