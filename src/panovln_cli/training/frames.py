"""Training frames rendered once from the simulator and cached on disk.

A frame is the observation of state ``t`` of an episode's expert trajectory: position = the
recorded gt location ``t`` (or the simulator replay of the gt actions when locations are
missing), heading = start heading + 15° per ``left`` − 15° per ``right`` before ``t``. It is
rendered exactly as evaluation renders (``sim.erp_height`` ERP — raised to the geometry encoder's
input height when one is on, ``samples.erp_render_height`` — or the perspective camera) and
resized to the size the policy consumes, then stored as PNG under

    CACHE/<scene>/<episode>/<mode>-<W>x<H>/<step:05d>.png

Writes are atomic (temp file + rename), so the cache is resumable after a crash, and shared by
epochs, DataLoader workers and ranks (each rank renders a disjoint shard, then all read).
"""

from __future__ import annotations

import logging
import math
import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..actions import LEFT, RIGHT, TURN_ANGLE_DEG
from ..errors import DataError
from ..fileio import atomic_write_bytes

log = logging.getLogger(__name__)
_SAFE = re.compile(r"[^A-Za-z0-9._-]+")


@dataclass(frozen=True)
class FrameKey:
    scene_id: str
    episode_id: str
    step: int
    size: tuple[int, int]  # (W, H)
    mode: str = "erp"  # "erp" | "perspective" | "depth" (range ERP at the depth encoder's size, 16-bit mm PNG)
    trajectory: str = ""  # fingerprint of the trajectory (trajectory_fingerprint): a rebuilt dataset
    #                      with the same episode ids never reads stale frames

    def relpath(self) -> Path:
        scene = _SAFE.sub("_", self.scene_id.replace("/", "__"))
        ep = _SAFE.sub("_", str(self.episode_id)) + (f"-{self.trajectory}" if self.trajectory else "")
        return Path(scene) / ep / f"{self.mode}-{self.size[0]}x{self.size[1]}" / f"{self.step:05d}.png"


def trajectory_fingerprint(episode: Any, sim_cfg: Any = None, erp_height: int | None = None) -> str:
    """A short hash of what the frames of an episode depend on (poses, render settings);
    ``erp_height`` is the ERP render height when it differs from ``sim_cfg.erp_height``."""
    import hashlib

    h = hashlib.blake2b(digest_size=6)
    h.update(str(episode.scene_id).encode())
    h.update(np.round(np.asarray(episode.start_position, dtype=np.float64), 4).tobytes())
    h.update(np.round(np.asarray(episode.start_rotation, dtype=np.float64), 5).tobytes())
    h.update(np.asarray(list(episode.gt_actions or []), dtype=np.int64).tobytes())
    if episode.gt_locations is not None:
        h.update(np.round(np.asarray(episode.gt_locations, dtype=np.float64), 4).tobytes())
    heads = episode.extra.get("_headings") if isinstance(episode.extra, dict) else None
    if heads is not None:
        h.update(np.round(np.asarray(heads, dtype=np.float64), 5).tobytes())
    if sim_cfg is not None:
        h.update(repr((sim_cfg.backend, int(erp_height or sim_cfg.erp_height), sim_cfg.perspective_width, sim_cfg.perspective_height,
                       sim_cfg.perspective_hfov_deg, sim_cfg.camera_height_m,
                       getattr(sim_cfg, "erp_sampling", None))).encode())
    return h.hexdigest()


def state_headings(start_heading: float, actions: Sequence[int], turn_deg: float = TURN_ANGLE_DEG) -> list[float]:
    """Heading before each action (len = len(actions) + 1): left adds, right subtracts."""
    step = math.radians(turn_deg)
    out = [float(start_heading)]
    for a in actions:
        h = out[-1] + (step if a == LEFT else -step if a == RIGHT else 0.0)
        out.append(h)
    return out


def trajectory_poses(episode: Any, sim: Any = None, turn_deg: float = TURN_ANGLE_DEG) -> list[tuple[np.ndarray, float]]:
    """(position, heading) of every state ``0 … len(actions)`` of the expert trajectory."""
    from ..erp import quat_to_heading

    acts = list(episode.gt_actions or [])
    heads = state_headings(quat_to_heading(episode.start_rotation), acts, turn_deg)
    recorded = episode.extra.get("_headings") if isinstance(episode.extra, dict) else None
    if recorded is not None and len(recorded) >= len(heads) - 1:  # a visited trajectory (DAgger)
        heads = [float(h) for h in recorded] + [float(recorded[-1])] * (len(heads) - len(recorded))
        heads = heads[: len(acts) + 1]
    locs = episode.gt_locations
    if locs is not None and len(locs) >= len(acts):
        pts = [np.asarray(p, dtype=np.float64) for p in locs]
        while len(pts) < len(heads):  # the stop state: where the last location is
            pts.append(pts[-1])
        return list(zip(pts[: len(heads)], heads))
    if sim is None:
        raise DataError(f"episode {episode.episode_id} has no gt locations", where="gt locations",
                        fix="provide {split}_gt.json.gz or let the simulator replay the gt actions")
    from ..sim.base import AgentState

    sim.load_scene(episode.scene_id)
    st = sim.reset(episode.start_position, episode.start_rotation)
    poses = [(np.asarray(st.position, dtype=np.float64), heads[0])]
    for i, a in enumerate(acts):
        if a == 0:
            poses.append(poses[-1])
            continue
        res = sim.step(int(a))
        poses.append((np.asarray(res.state.position, dtype=np.float64), heads[i + 1]))
    sim.set_state(AgentState.from_heading(poses[0][0], heads[0]))
    return poses


def encode_png(rgb: np.ndarray) -> bytes:
    import cv2

    ok, buf = cv2.imencode(".png", np.ascontiguousarray(rgb[..., ::-1]), [cv2.IMWRITE_PNG_COMPRESSION, 1])
    if not ok:
        raise DataError("PNG encoding failed", where="frame cache")
    return buf.tobytes()


def decode_png(data: bytes) -> np.ndarray:
    import cv2

    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if img is None:
        raise DataError("corrupt cached frame", where="frame cache", fix="delete the file; it is re-rendered")
    return np.ascontiguousarray(img[..., ::-1])


DEPTH_PNG_SCALE = 1000.0  # depth frames: uint16 millimetres (max 65.5 m; the depth encoder clamps at 20 m)


def encode_depth_png(depth: np.ndarray) -> bytes:
    import cv2

    mm = np.clip(np.nan_to_num(depth, nan=0.0, posinf=65.535) * DEPTH_PNG_SCALE, 0, 65535).astype(np.uint16)
    ok, buf = cv2.imencode(".png", mm, [cv2.IMWRITE_PNG_COMPRESSION, 1])
    if not ok:
        raise DataError("PNG encoding failed", where="frame cache")
    return buf.tobytes()


def decode_depth_png(data: bytes) -> np.ndarray:
    import cv2

    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if img is None or img.dtype != np.uint16:
        raise DataError("corrupt cached depth frame", where="frame cache", fix="delete the file; it is re-rendered")
    return img.astype(np.float32) / DEPTH_PNG_SCALE


class FrameCache:
    def __init__(self, root: str | Path, sim_cfg: Any, *, perspective_hfov_deg: float = 90.0,
                 erp_height: int | None = None):
        self.root = Path(root)
        self.sim_cfg = sim_cfg
        # RGB ERPs are rendered at this height (``samples.erp_render_height``: sim.erp_height, raised to
        # the geometry encoder's input height), then resized to the key's size
        self.erp_height = int(erp_height or sim_cfg.erp_height)
        self.hfov = perspective_hfov_deg

    def path(self, key: FrameKey) -> Path:
        return self.root / key.relpath()

    def has(self, key: FrameKey) -> bool:
        return self.path(key).is_file()

    def load(self, key: FrameKey) -> np.ndarray:
        p = self.path(key)
        try:
            data = p.read_bytes()
            return decode_depth_png(data) if key.mode == "depth" else decode_png(data)
        except FileNotFoundError:
            raise DataError(f"frame {key.relpath()} is not cached", where=str(self.root),
                            fix="run the render pre-pass (FrameCache.ensure) before training") from None

    def render(self, sim: Any, position: np.ndarray, heading: float, size: tuple[int, int], mode: str) -> np.ndarray:
        from ..sim.base import AgentState

        state = AgentState.from_heading(position, heading)
        if mode == "depth":
            from ..policy.geometry import depth_input

            obs = sim.render_erp(self.sim_cfg.erp_height, depth=True, state=state)
            return depth_input(obs.depth, size)
        if mode == "perspective":
            obs = sim.render_perspective(self.hfov, self.sim_cfg.perspective_width,
                                         self.sim_cfg.perspective_height, depth=False, state=state)
        else:
            obs = sim.render_erp(self.erp_height, depth=False, state=state)
        return self._rgb_at(obs.rgb, size)

    def render_pose(self, sim: Any, position: np.ndarray, heading: float,
                    keys: Sequence[FrameKey]) -> list[tuple[FrameKey, np.ndarray]]:
        """The images of ``keys``, all at one pose, from as few ray casts as possible: every RGB ERP
        size is resized from one render, and the range ERP comes from the same cast when its render
        height is the RGB one (the same pixels as :meth:`render` per key)."""
        from ..sim.base import AgentState

        rgb = [k for k in keys if k.mode == "erp"]
        dep = [k for k in keys if k.mode == "depth"]
        out: list[tuple[FrameKey, np.ndarray]] = []
        if len(rgb) + len(dep) > 1:
            state = AgentState.from_heading(position, heading)
            one_cast = bool(rgb and dep and self.erp_height == int(self.sim_cfg.erp_height))
            if rgb:
                obs = sim.render_erp(self.erp_height, depth=one_cast, state=state)
                out += [(k, self._rgb_at(obs.rgb, k.size)) for k in rgb]
            if dep:
                if not one_cast:
                    obs = sim.render_erp(self.sim_cfg.erp_height, depth=True, state=state)
                from ..policy.geometry import depth_input

                out += [(k, depth_input(obs.depth, k.size)) for k in dep]
            keys = [k for k in keys if k.mode not in ("erp", "depth")]
        return out + [(k, self.render(sim, position, heading, k.size, k.mode)) for k in keys]

    @staticmethod
    def _rgb_at(rgb: np.ndarray, size: tuple[int, int]) -> np.ndarray:
        from ..erp import resize

        if (rgb.shape[1], rgb.shape[0]) != tuple(size):
            rgb = resize(rgb, size[0], size[1])
        return np.ascontiguousarray(rgb, dtype=np.uint8)

    def ensure(self, keys: Iterable[FrameKey], episodes: dict[tuple[str, str], Any], *, sim: Any = None,
               rank: int = 0, world_size: int = 1, workers: int = 1,
               progress: Callable[[int, int, str], None] | None = None) -> int:
        """Render every missing frame of ``keys`` (this rank's share of the episodes); returns the count.

        ``episodes`` maps (scene_id, episode_id) to the episode. ``workers`` > 1 (and no ``sim``
        given): the episodes are rendered in a pool of that many processes (:mod:`.prep_pool`); the
        files are the same."""
        by_ep: dict[tuple[str, str], list[FrameKey]] = {}
        for k in keys:
            by_ep.setdefault((k.scene_id, k.episode_id), []).append(k)
        ep_ids = sorted(by_ep)[rank::world_size]
        todo = {e: [k for k in sorted(set(by_ep[e]), key=lambda k: (k.step, k.size, k.mode)) if not self.has(k)]
                for e in ep_ids}
        todo = {e: ks for e, ks in todo.items() if ks}
        total = sum(len(v) for v in todo.values())
        if total == 0:
            return 0
        order = sorted(todo, key=lambda e: (str(episodes[e].extra.get("_scenes_dir", "")), e))
        if workers > 1 and sim is None and len(order) > 1:
            from . import prep_pool

            chunks = prep_pool.chunked(order, [len(todo[e]) for e in order],
                                       max(1, min(PREP_CHUNK_FRAMES, total // (4 * workers))))
            done = 0

            def finished(i: int, n: int) -> None:
                nonlocal done
                done += n
                if progress:
                    progress(done, total, f"render: {episodes[chunks[i][-1]].scene_id}")

            prep_pool.run_chunks(_render_chunk, [(self, {e: todo[e] for e in c}, {e: episodes[e] for e in c})
                                                 for c in chunks], workers, self.sim_cfg, finished)
            return done
        from ..sim.base import SimulatorPerScenesDir

        with SimulatorPerScenesDir(self.sim_cfg) as sims:
            return self._render_episodes(order, todo, episodes, sims, sim, progress, total)

    def _render_episodes(self, order: Sequence[tuple[str, str]], todo: dict[tuple[str, str], list[FrameKey]],
                         episodes: dict[tuple[str, str], Any], sims: Any, sim: Any = None,
                         progress: Callable[[int, int, str], None] | None = None, total: int = 0) -> int:
        from itertools import groupby

        done = 0
        for e in order:
            ep = episodes[e]
            cur = sim if sim is not None else sims.get(str(ep.extra.get("_scenes_dir", self.sim_cfg.scenes_dir)))
            if cur.scene_id != ep.scene_id:
                cur.load_scene(ep.scene_id)
            poses = trajectory_poses(ep, cur)
            for step, at_pose in groupby(todo[e], key=lambda k: k.step):
                if not 0 <= step < len(poses):
                    raise DataError(f"episode {e} has no state {step}", where="training samples")
                pos, head = poses[step]
                for k, img in self.render_pose(cur, pos, head, list(at_pose)):
                    p = self.path(k)
                    p.parent.mkdir(parents=True, exist_ok=True)
                    atomic_write_bytes(p, encode_depth_png(img) if k.mode == "depth" else encode_png(img))
                    done += 1
                    if progress:
                        progress(done, total, f"render: {ep.scene_id}")
        return done


PREP_CHUNK_FRAMES = 400  # frames per pool task: progress every few seconds, little scheduling overhead


def _render_chunk(cache: FrameCache, todo: dict[tuple[str, str], list[FrameKey]],
                  episodes: dict[tuple[str, str], Any]) -> int:
    """One pool task of :meth:`FrameCache.ensure`: render ``todo`` with this worker's simulators."""
    from .prep_pool import worker_sims

    return cache._render_episodes(list(todo), todo, episodes, worker_sims())
