"""habitat backend: config translation and conventions against the fake habitat_sim; real tests
(marked ``habitat``) run only where habitat-sim is installed."""

from __future__ import annotations

import importlib
import math
import os
import sys

import numpy as np
import pytest

from panovln_cli.actions import FORWARD, LEFT, RIGHT, STOP
from panovln_cli.config.sections.sim import SimConfig
from panovln_cli.erp import erp_ray_directions
from panovln_cli.errors import MissingDependencyError, SimulatorError
from panovln_cli.sim import habitat_config as hc
from panovln_cli.sim.base import AgentState, Simulator, make_simulator

FAKES = os.path.join(os.path.dirname(__file__), "..", "fakes")


def _real_habitat_available() -> bool:
    try:
        import habitat_sim

        return not getattr(habitat_sim, "__version__", "").endswith("-fake")
    except ImportError:
        return False


@pytest.fixture
def fake_hs(monkeypatch):
    """Put tests/fakes first on sys.path and import the fake ``habitat_sim`` in place of any real one."""
    for name in [m for m in sys.modules if m == "habitat_sim" or m.startswith("habitat_sim.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.syspath_prepend(os.path.abspath(FAKES))
    hs = importlib.import_module("habitat_sim")
    assert hs.__version__.endswith("-fake")
    monkeypatch.setattr(hs, "FORWARD_AT_EDGE", False)
    yield hs
    for name in [m for m in sys.modules if m == "habitat_sim" or m.startswith("habitat_sim.")]:
        sys.modules.pop(name, None)


@pytest.fixture
def scene(tmp_path):
    p = tmp_path / "mp3d" / "X" / "X.glb"
    p.parent.mkdir(parents=True)
    p.write_bytes(b"glTF")  # the fake never reads it; the backend checks that it exists
    return tmp_path


def _cfg(scenes_dir, **kw):
    base = {"backend": "habitat", "scenes_dir": str(scenes_dir), "erp_height": 32, "perspective_width": 40,
                "perspective_height": 30, "perspective_hfov_deg": 90.0}
    base.update(kw)
    return SimConfig(**base)


def test_missing_habitat_sim_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "habitat_sim", None)  # import fails
    from panovln_cli.sim.habitat import HabitatSimulator

    with pytest.raises(MissingDependencyError) as ei:
        HabitatSimulator(SimConfig(backend="habitat"))
    assert "conda install habitat-sim headless -c conda-forge -c aihabitat" in str(ei.value)
    assert ei.value.exit_code == 2


def test_config_translation(fake_hs):
    cfg = _cfg("/data", agent_radius_m=0.18, agent_height_m=0.88, camera_height_m=0.8, turn_angle_deg=30,
               forward_step_m=0.5, allow_sliding=False, gpu_device_id=3, max_step_height_m=0.15,
               habitat_scene_dataset_config="hm3d.scene_dataset_config.json")
    conf = hc.configuration(fake_hs, cfg, "/data/mp3d/X/X.glb", seed=7)
    s = conf.sim_cfg
    assert isinstance(s, fake_hs.SimulatorConfiguration)
    assert (s.scene_id, s.gpu_device_id, s.allow_sliding, s.enable_physics, s.random_seed) == \
        ("/data/mp3d/X/X.glb", 3, False, False, 7)
    assert s.scene_dataset_config_file == "hm3d.scene_dataset_config.json"
    (agent,) = conf.agents
    assert isinstance(agent, fake_hs.agent.AgentConfiguration)
    assert (agent.height, agent.radius) == (0.88, 0.18)
    acts = agent.action_space
    assert acts["move_forward"].name == "move_forward" and acts["move_forward"].actuation.amount == 0.5
    assert acts["turn_left"].actuation.amount == 30 and acts["turn_right"].name == "turn_right"
    specs = {sp.uuid: sp for sp in agent.sensor_specifications}
    erp, erp_d = specs[hc.RGB_ERP], specs[hc.DEPTH_ERP]
    assert isinstance(erp, fake_hs.EquirectangularSensorSpec)
    assert erp.sensor_type == fake_hs.SensorType.COLOR and erp_d.sensor_type == fake_hs.SensorType.DEPTH
    assert erp.sensor_subtype == fake_hs.SensorSubType.EQUIRECTANGULAR and erp.resolution == [32, 64]
    assert erp.position == [0.0, 0.8, 0.0] and erp_d.channels == 1
    pin = specs[hc.RGB_PIN]
    assert isinstance(pin, fake_hs.CameraSensorSpec) and pin.sensor_subtype == fake_hs.SensorSubType.PINHOLE
    assert pin.resolution == [30, 40] and pin.hfov == 90.0
    nm = hc.navmesh_settings(fake_hs, cfg)
    assert (nm.agent_radius, nm.agent_height, nm.agent_max_climb) == (0.18, 0.88, 0.15)
    no_depth = hc.sensor_specs(fake_hs, _cfg("/d", depth=False))
    assert {sp.uuid for sp in no_depth} == {hc.RGB_ERP, hc.RGB_PIN}


def test_quaternion_round_trip(fake_hs):
    q = [0.0, math.sin(0.35), 0.0, math.cos(0.35)]
    assert np.allclose(hc.from_habitat_rotation(hc.to_habitat_rotation(fake_hs, q)), q)
    assert np.allclose(hc.from_habitat_rotation(np.array(q)), q)


def test_depth_conversion_to_range():
    planar = 4.0 * np.abs(erp_ray_directions(64, 32)).max(axis=-1)
    planar[0, 0] = 0.0
    r = hc.erp_depth_to_range(planar)
    assert r.dtype == np.float32 and np.isinf(r[0, 0]) and np.allclose(r[1:], 4.0, rtol=1e-5)
    edge = hc.erp_depth_to_range(np.roll(planar, 32, axis=1), "edge")
    assert np.allclose(edge[1:], 4.0, rtol=1e-5)


def test_backend_over_the_fake(fake_hs, scene):
    from panovln_cli.sim.habitat import HabitatSimulator

    sim = make_simulator(_cfg(scene))
    assert isinstance(sim, HabitatSimulator) and isinstance(sim, Simulator)
    sim.load_scene("mp3d/X/X.glb")
    assert sim.scene_id == "mp3d/X/X.glb"
    with pytest.raises(SimulatorError):
        sim.get_state()
    st = sim.reset([0, 0, 0], [0, 0, 0, 1])
    assert st.heading == pytest.approx(0.0)
    # the fake's red marker is straight ahead: heading-centred ERP puts it at W/2
    obs = sim.render_erp()
    assert obs.rgb.shape == (32, 64, 3) and obs.rgb.dtype == np.uint8
    red = np.nonzero((obs.rgb[..., 0] == 255) & (obs.rgb[..., 1] == 0))[1]
    assert abs(red.mean() - 32) < 1.5
    assert obs.depth.dtype == np.float32 and np.allclose(obs.depth, 4.0, rtol=1e-4)  # range, not planar
    p = sim.render_perspective()
    assert p.rgb.shape == (30, 40, 3) and np.allclose(p.depth, 4.0, rtol=1e-4)
    r = sim.step(LEFT)
    assert r.state.heading == pytest.approx(math.radians(15)) and not r.collided
    red = np.nonzero(sim.render_erp().rgb[..., 0] == 255)[1]
    assert abs(red.mean() - (32 + 64 * 15 / 360)) < 1.5  # turning left moves content right
    sim.step(RIGHT)
    r = sim.step(FORWARD)
    assert np.allclose(r.state.position, [0, 0, -0.25], atol=1e-6)
    assert sim.step(STOP).stopped
    # another pose, rendered without moving the agent
    o2 = sim.render_erp(16, state=AgentState.from_heading([0, 0, 0], math.pi / 2))
    assert o2.rgb.shape == (16, 32, 3) and np.allclose(sim.get_state().position, [0, 0, -0.25], atol=1e-6)
    # navigation
    assert sim.geodesic_distance([0, 0, 0], [3, 0, 4]) == pytest.approx(5.0)
    assert sim.geodesic_distance([0, 0, 0], [[3, 0, 4], [1, 0, 0]]) == pytest.approx(1.0)
    assert sim.geodesic_distance([0, 0, 0], [30, 0, 0]) == math.inf
    assert sim.geodesic_distance([0, 0, 0], [math.nan, 0, 0]) == math.inf
    assert sim.geodesic_distance("bad", [0, 0, 0]) == math.inf
    assert sim.is_navigable([1, 0, 1]) and not sim.is_navigable([9, 0, 0])
    a = sim.sample_navigable_point(np.random.default_rng(5))
    b = sim.sample_navigable_point(np.random.default_rng(5))
    assert np.array_equal(a, b) and sim.is_navigable(a)
    path = sim.shortest_path([0, 0, 0], [2, 0, 0])
    assert len(path) == 2 and np.allclose(path[-1], [2, 0, 0])
    m = sim.topdown_map()
    assert m.mask.dtype == bool and m.origin_xz == (-5.0, -5.0)
    sim.close()


def test_collisions_and_sliding_flags(fake_hs, scene):
    from panovln_cli.sim.habitat import HabitatSimulator

    sim = HabitatSimulator(_cfg(scene))
    sim.load_scene(str(scene / "mp3d/X/X.glb"))
    sim.reset([0, 0, -4.9], [0, 0, 0, 1])
    r = sim.step(FORWARD)
    assert r.collided and r.state.position[2] == pytest.approx(-5.0)
    stiff = HabitatSimulator(_cfg(scene, allow_sliding=False))
    stiff.load_scene("mp3d/X/X.glb")
    stiff.reset([0, 0, -4.9], [0, 0, 0, 1])
    r = stiff.step(FORWARD)
    assert r.collided and r.state.position[2] == pytest.approx(-4.9)


def test_older_builds_with_forward_at_the_seam(fake_hs, scene, monkeypatch):
    from panovln_cli.sim.habitat import HabitatSimulator

    monkeypatch.setattr(fake_hs, "FORWARD_AT_EDGE", True)
    sim = HabitatSimulator(_cfg(scene, habitat_erp_forward="edge"))
    sim.load_scene("mp3d/X/X.glb")
    sim.reset([0, 0, 0], [0, 0, 0, 1])
    red = np.nonzero(sim.render_erp().rgb[..., 0] == 255)[1]
    assert abs(red.mean() - 32) < 1.5


def test_follower_runs_on_the_habitat_backend(fake_hs, scene):
    from panovln_cli.sim.follower import shortest_path_actions
    from panovln_cli.sim.habitat import HabitatSimulator

    sim = HabitatSimulator(_cfg(scene))
    sim.load_scene("mp3d/X/X.glb")
    sim.reset([0, 0, 0], [0, 0, 0, 1])
    actions, locs = shortest_path_actions(sim, AgentState.from_heading([0, 0, 0], 0.0), [2, 0, 2])
    assert actions[-1] == STOP and np.hypot(locs[-1][0] - 2, locs[-1][2] - 2) <= 0.25


@pytest.mark.habitat
@pytest.mark.skipif(not _real_habitat_available(), reason="habitat-sim is not installed")
def test_real_habitat_erp_is_heading_centred():
    """With a real scene (PANOVLN_HABITAT_TEST_SCENE), the ERP centre sees what the pinhole sees."""
    scene_path = os.environ.get("PANOVLN_HABITAT_TEST_SCENE")
    if not scene_path:
        pytest.skip("set PANOVLN_HABITAT_TEST_SCENE to a .glb with its .navmesh")
    from panovln_cli.sim.habitat import HabitatSimulator

    sim = HabitatSimulator(SimConfig(backend="habitat", erp_height=256, perspective_width=64,
                                     perspective_height=64))
    sim.load_scene(scene_path)
    p = sim.sample_navigable_point(np.random.default_rng(0))
    sim.reset(p, [0, 0, 0, 1])
    erp, pin = sim.render_erp(), sim.render_perspective()
    centre = float(np.median(erp.depth[120:136, 248:264]))
    assert centre == pytest.approx(float(np.median(pin.depth[28:36, 28:36])), rel=0.1)
    sim.close()


def test_collision_comes_from_the_step_observations_as_habitat_sim_returns_it(fake_hs, scene):
    """habitat-sim reports a collision only as ``obs["collided"]`` from ``Simulator.step``."""
    from panovln_cli.sim.habitat import HabitatSimulator

    sim = HabitatSimulator(_cfg(scene))
    sim.load_scene("mp3d/X/X.glb")
    sim.reset([0, 0, -4.9], [0, 0, 0, 1])
    raw = sim._sim
    assert not hasattr(raw, "previous_step_collided")  # habitat-lab's wrapper has it, habitat-sim does not
    obs = raw.step("move_forward")
    assert obs["collided"] is True
    sim.reset([0, 0, -4.9], [0, 0, 0, 1])
    assert sim.step(FORWARD).collided
    assert not sim.step(LEFT).collided


def test_set_state_rejections_are_wrapped_like_habitat_sims_validators(fake_hs, scene):
    from panovln_cli.sim.habitat import HabitatSimulator

    sim = HabitatSimulator(_cfg(scene))
    sim.load_scene("mp3d/X/X.glb")
    raw_agent = sim._sim.get_agent(0)
    bad = fake_hs.agent.AgentState()
    bad.position = np.array([np.nan, 0, 0], np.float32)
    with pytest.raises(ValueError, match="non-finite"):
        raw_agent.set_state(bad)  # the fake refuses what habitat-sim's attr validators refuse
    with pytest.raises(SimulatorError, match="unit quaternion"):
        sim.reset([0, 0, 0], [0, 0, 0, 2.0])
    with pytest.raises(SimulatorError, match="finite"):
        sim.reset([0, float("inf"), 0], [0, 0, 0, 1])
    sim.reset([0, 0, 0], [0, 0, 0, 1])  # a valid state still works afterwards
