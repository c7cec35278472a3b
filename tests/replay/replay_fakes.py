"""A tiny in-memory simulator and hand-made eval runs for the replay tests.

FakeSim: a 10 × 8 m room with one interior wall; panoramas are coloured by world direction (so
they turn with the heading) and darkened with distance from the room centre.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from panovln_cli.erp import agent_to_world, erp_ray_directions
from panovln_cli.sim.base import AgentState, Observation, StepResult, TopDownMap

CELL = 0.05


class FakeSim:
    name = "fake"

    def __init__(self, sim_cfg=None, **kw):
        self._scene = None
        self._state = AgentState.from_heading([0, 0, 0], 0.0)
        self.renders = 0
        self.missing = set(kw.get("missing", ()))

    def load_scene(self, scene_id: str) -> None:
        if scene_id in self.missing or "missing" in scene_id:
            raise FileNotFoundError(f"no such scene: {scene_id}")
        self._scene = scene_id

    @property
    def scene_id(self):
        return self._scene

    def reset(self, position, rotation):
        self._state = AgentState(np.asarray(position, float), np.asarray(rotation, float))
        return self._state

    def step(self, action):
        return StepResult(self._state)

    def get_state(self):
        return self._state

    def set_state(self, state):
        self._state = state

    def render_erp(self, height=None, *, depth=True, state=None):
        h = height or 64
        st = state or self._state
        d = erp_ray_directions(2 * h, h)
        w = agent_to_world(d.reshape(-1, 3), st.heading).reshape(h, 2 * h, 3)
        az = np.arctan2(w[..., 0], -w[..., 2])
        rgb = np.empty((h, 2 * h, 3), np.float32)
        rgb[..., 0] = 0.5 + 0.5 * np.cos(az)
        rgb[..., 1] = 0.5 + 0.5 * np.sin(az)
        rgb[..., 2] = 0.5 + 0.5 * w[..., 1]
        shade = 1.0 - 0.04 * math.hypot(st.position[0] - 5, st.position[2] - 4)
        self.renders += 1
        return Observation((np.clip(rgb * shade, 0, 1) * 255).astype(np.uint8), None, "erp")

    def render_perspective(self, *a, **k):
        raise NotImplementedError

    def geodesic_distance(self, a, b):
        return float(np.linalg.norm(np.asarray(a) - np.asarray(b)))

    def is_navigable(self, p):
        return True

    def sample_navigable_point(self, rng):
        return np.array([5.0, 0.0, 4.0])

    def shortest_path(self, a, b):
        return [np.asarray(a), np.asarray(b)]

    def topdown_map(self):
        rows, cols = int(8 / CELL), int(10 / CELL)
        mask = np.ones((rows, cols), bool)
        mask[:4, :] = mask[-4:, :] = False
        mask[:, :4] = mask[:, -4:] = False
        mask[int(5.5 / CELL) : int(5.7 / CELL), int(4 / CELL) :] = False  # interior wall at z = 5.5 m
        return TopDownMap(mask, (0.0, 0.0), CELL)

    def close(self):
        pass


def make_actions():
    """forward ×16, left ×6 (90°), forward ×10, right ×3, forward ×6, stop."""
    return [1] * 16 + [2] * 6 + [1] * 10 + [3] * 3 + [1] * 6 + [0]


def simulate(start, heading, actions, step=0.25, turn=15.0):
    p = np.asarray(start, float)
    h = heading
    pos, heads = [p.copy()], [h]
    for a in actions:
        if a == 1:
            p = p + step * np.array([-math.sin(h), 0.0, -math.cos(h)])
        elif a == 2:
            h += math.radians(turn)
        elif a == 3:
            h -= math.radians(turn)
        pos.append(p.copy())
        heads.append(h)
    return np.array(pos), np.array(heads)


def make_record(
    episode_id="7",
    actions=None,
    horizon=18,
    executed=6,
    seed=0,
    scene="fake/room.glb",
    start=(1.0, 0.0, 4.8),
    heading=math.radians(-90),
):
    """A §4.2 record: heading +X from (1, 4.8), left to −Z, then right by 45°; stays in the room."""
    rng = np.random.default_rng(seed)
    actions = make_actions() if actions is None else actions
    pos, heads = simulate(start, heading, actions)
    goal = pos[-1] + np.array([0.4, 0.0, -0.3])
    geo = [float(np.linalg.norm(p - goal)) for p in pos]
    ref = pos[::4] + np.array([0.0, 0.0, 0.35])
    plans, s = [], 0
    while s < len(actions):
        u = np.sort(rng.uniform(0.01, 0.6, horizon)) * np.linspace(0.5, 1.5, horizon)
        words = ["forward"] * horizon
        e = min(executed, len(actions) - s)
        plans.append(
            {
                "step": s,
                "actions": words,
                "uncertainty": [float(x) for x in u],
                "executed": e,
                "latency_s": 0.05,
            }
        )
        s += e
    pl = float(np.sum(np.linalg.norm(np.diff(pos, axis=0), axis=1)))
    return {
        "episode_id": str(episode_id),
        "scene_id": scene,
        "instruction": "Walk straight down the hallway, turn right at the end, go past the kitchen "
        "and stop beside the wooden table.",
        "positions": pos.tolist(),
        "geodesic_to_goal": geo,
        "reference_locations": ref.tolist(),
        "actions": actions,
        "stop_called": True,
        "plans": plans,
        "start_rotation": [0.0, math.sin(heading / 2), 0.0, math.cos(heading / 2)],
        "goals": [{"position": goal.tolist(), "radius": 3.0}],
        "ne": geo[-1],
        "os": 1.0,
        "success": 1.0,
        "spl": 0.9,
        "ndtw": 0.8,
        "sdtw": 0.8,
        "path_length": pl,
        "steps": len(actions),
        "calls": len(plans),
    }


def make_run(path: Path, records=None, *, overrides=(), summary=None, version=None) -> Path:
    """Write a run directory (config.resolved.yaml, meta.json, episodes.jsonl, summary.json)."""
    from panovln_cli.config import load_config
    from panovln_cli.rundir import prepare_run_dir

    loaded = load_config(None, list(overrides))
    prepare_run_dir(path, loaded, command=["panovln", "eval", "(test)"])
    if version is not None:
        meta = json.loads((path / "meta.json").read_text())
        meta["version"] = version
        (path / "meta.json").write_text(json.dumps(meta))
    records = [make_record()] if records is None else records
    with open(path / "episodes.jsonl", "w") as f:
        f.writelines(json.dumps(r) + "\n" for r in records)
    if summary is not None:
        (path / "summary.json").write_text(json.dumps(summary))
    return path


def make_trial(path: Path, *, calls=5, setting="Hallway", yup=True, frames=False) -> Path:
    """A §4.4 trial: per call a 0.4–0.9 s wait, 2–3 s of motion; one 1.6 s pause before call 3."""
    t = 0.0
    ev = [
        {
            "t": 0.0,
            "event": "start",
            "setting": setting,
            "instruction": "Go down the hallway and stop at the door.",
        }
    ]
    x = 0.0
    yaw = 0.0
    for k in range(calls):
        if k == 3:
            t += 1.6  # a long stationary interval (pause) before this request
        req = {"t": round(t, 3), "event": "request", "call": k}
        if frames:
            import imageio.v3 as iio

            (path.parent / "frames").mkdir(exist_ok=True)
            st = AgentState.from_heading([1 + 0.5 * k, 0, 4], 0.3 * k)
            iio.imwrite(path.parent / "frames" / f"call{k}.png", FakeSim().render_erp(48, state=st).rgb)
            req["frame"] = f"frames/call{k}.png"
        ev.append(req)
        t += 0.4 + 0.1 * k
        ev.append({"t": round(t, 3), "event": "response", "call": k, "latency_s": 0.3, "executed": 6})
        ev.append({"t": round(t, 3), "event": "motion_start"})
        for _ in range(5):
            t += 0.5
            x += 0.25
            yaw += 0.05
            p = [x, 0.0, -0.1 * x * x] if yup else [x, 0.1 * x * x, 0.0]
            ev.append({"t": round(t, 3), "event": "pose", "position": p, "yaw": yaw})
        ev.append({"t": round(t, 3), "event": "motion_end"})
    t += 0.3
    ev.append({"t": round(t, 3), "event": "end", "reason": "stop", "success": True, "ne": 1.2})
    path.write_text("".join(json.dumps(e) + "\n" for e in ev))
    return path


def make_plot_runs(root: Path) -> dict:
    """Small synthetic runs for every plot: horizon grid (ERP/perspective), data-scale grid, stats."""
    horizon, scale = [], []
    sr = {"erp": {4: 40.0, 8: 48.0, 18: 60.0}, "perspective": {4: 45.0, 8: 42.0, 18: 35.0}}
    for obs, by_h in sr.items():
        for h, v in by_h.items():
            horizon.append(
                make_run(
                    root / f"h{h}_{obs}",
                    [make_record(horizon=h, executed=min(6, h))],
                    overrides=[f"policy.horizon={h}", f"policy.observation={obs}"],
                    summary={"SR": v, "SPL": v - 5},
                )
            )
    for src, base in (("ours", 50.0), ("r2r", 40.0)):
        for k, n in enumerate((1000, 4000, 16000)):
            scale.append(
                make_run(
                    root / f"d_{src}_{n}",
                    [make_record()],
                    overrides=[f"replay.data_source={src}", f"replay.train_size={n}"],
                    summary={"SR": base + 6 * k},
                )
            )
    rng = np.random.default_rng(1)
    stats = []
    for name, n in (("R2R-CE", 400), ("RxR-CE", 600)):
        d = root / f"stats_{name}"
        d.mkdir(parents=True, exist_ok=True)
        angles = np.concatenate([rng.uniform(0, 30, n), rng.uniform(30, 180, n)])
        (d / "stats.json").write_text(json.dumps({"name": name, "turn_angles_deg": angles.tolist()}))
        stats.append(d)
    return {"horizon": horizon, "scale": scale, "stats": stats}


def read_png(path) -> np.ndarray:
    import imageio.v3 as iio

    return np.asarray(iio.imread(path))[..., :3]


def is_blue(px) -> bool:
    r, g, b = (int(v) for v in px[:3])
    return b > 150 and b - r > 80 and b - g > 50


def is_green(px) -> bool:
    r, g, b = (int(v) for v in px[:3])
    return g > 110 and g - r > 50 and g - b > 40


def colour_near(img, col, row, pred, radius=1) -> bool:
    """``pred`` holds for some pixel within ``radius`` of (col, row) (anti-aliasing tolerance)."""
    c, r = int(round(col)), int(round(row))
    for dr in range(-radius, radius + 1):
        for dc in range(-radius, radius + 1):
            rr, cc = r + dr, c + dc
            if 0 <= rr < img.shape[0] and 0 <= cc < img.shape[1] and pred(img[rr, cc]):
                return True
    return False


def assert_not_blank(img, min_colours=50):
    flat = img.reshape(-1, 3)
    assert flat.std() > 10, "image is blank"
    assert len(np.unique(flat[:: max(1, len(flat) // 20000)], axis=0)) >= min_colours
