"""Embree ray casting (embreex) and shading of ERPs and pinhole views.

* :class:`RayCaster` wraps one Embree scene; ``cast`` splits the rays into contiguous chunks over
  a thread pool (one embreex call is single-threaded and releases the GIL).
* :class:`Renderer` turns hits into RGB + range depth. Lighting is a fixed two-sided directional
  light plus ambient, baked per face at load time, so shading a pixel is one gather for
  face-coloured meshes, a barycentric blend for vertex colours and a texel gather (all textures
  packed in one buffer) for UV-textured meshes. Ray directions come cached from ``erp.py``.

Depth is the range along the ray in metres, float32, ``inf`` where nothing was hit
(``Observation.depth`` convention); RGB is :data:`BACKGROUND` there.
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache

import numpy as np

from ..erp import erp_ray_directions, lonlat_to_dir, perspective_ray_directions
from ..errors import MissingDependencyError
from .scene import SceneMesh

BACKGROUND = (0, 0, 0)
LIGHT_DIR = (0.3, 0.85, 0.45)  # towards the light; mostly from above so walls of different
AMBIENT = 0.45                  # orientations get distinct shades
DIFFUSE = 0.55
MISS_T = 1e30  # embree reports tfar = 1e37 on a miss


def default_threads() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def face_light(normals: np.ndarray) -> np.ndarray:
    """(F,) light factor in [AMBIENT, 1] of a two-sided Lambertian face under LIGHT_DIR."""
    light = np.asarray(LIGHT_DIR, dtype=np.float64)
    light /= np.linalg.norm(light)
    return (AMBIENT + DIFFUSE * np.abs(normals.astype(np.float64) @ light)).astype(np.float32)


class RayCaster:
    """First-hit queries on a triangle soup; thread-split, returns ``(distance, face_id, u, v)``."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, threads: int | None = None,
                 min_chunk: int = 8192):
        try:
            from embreex import rtcore_scene
            from embreex.mesh_construction import TriangleMesh
        except ImportError as e:  # pragma: no cover - core dependency
            raise MissingDependencyError("embreex", install="pip install embreex",
                                         purpose="the embedded mesh simulator") from e
        self._scene = rtcore_scene.EmbreeScene()
        self._keep = (np.ascontiguousarray(vertices, dtype=np.float32),
                      np.ascontiguousarray(faces, dtype=np.int32))
        TriangleMesh(self._scene, self._keep[0], self._keep[1])
        self.threads = int(threads or default_threads())
        self.min_chunk = min_chunk
        self._pool = ThreadPoolExecutor(self.threads) if self.threads > 1 else None

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False)
            self._pool = None

    def chunks(self, n: int) -> list[slice]:
        k = max(1, min(self.threads, n // self.min_chunk))
        bounds = np.linspace(0, n, k + 1).astype(int)
        return [slice(int(a), int(b)) for a, b in itertools.pairwise(bounds) if b > a]

    def map_chunks(self, fn: Callable[[slice], None], n: int) -> None:
        """Run ``fn(chunk)`` over contiguous chunks of ``range(n)``, in parallel when possible."""
        parts = self.chunks(n)
        if self._pool is None or len(parts) == 1:
            for s in parts:
                fn(s)
            return
        for f in [self._pool.submit(fn, s) for s in parts]:
            f.result()

    def _run(self, origins: np.ndarray, directions: np.ndarray, dists: np.ndarray | None):
        o = np.require(origins, np.float32, ["C", "W"])
        d = np.require(directions, np.float32, ["C", "W"])
        if dists is None:
            r = self._scene.run(o, d, output=1)
        else:
            r = self._scene.run(o, d, dists=np.require(dists, np.float32, ["C", "W"]), output=1)
        prim = r["primID"]
        t = r["tfar"]
        t = np.where(prim >= 0, t, np.float32(np.inf))
        return t, prim, r["u"], r["v"], r["Ng"]

    def _run_prim(self, origins: np.ndarray, directions: np.ndarray) -> np.ndarray:
        """Face ids (-1 on miss) only: the same first-hit query as :meth:`_run` without copying out
        distances, barycentrics and normals (images that need neither depth nor interpolation)."""
        return self._scene.run(np.require(origins, np.float32, ["C", "W"]),
                               np.require(directions, np.float32, ["C", "W"]))

    def cast(self, origins, directions, max_dist=None, *, with_normals: bool = False):
        """Rays (N,3) -> distances (N,) float32 (inf on miss; in units of |direction|),
        face ids (N,) int32 (-1 on miss), barycentrics u, v; plus geometric normals if asked."""
        origins = np.atleast_2d(np.asarray(origins, dtype=np.float32))
        directions = np.atleast_2d(np.asarray(directions, dtype=np.float32))
        n = max(len(origins), len(directions))
        origins = np.require(np.broadcast_to(origins, (n, 3)), np.float32, ["C", "W"])
        directions = np.require(np.broadcast_to(directions, (n, 3)), np.float32, ["C", "W"])
        dists = None
        if max_dist is not None:
            dists = np.require(np.broadcast_to(np.asarray(max_dist, np.float32), (n,)), np.float32, ["C", "W"])
        t = np.empty(n, np.float32)
        prim = np.empty(n, np.int32)
        u = np.empty(n, np.float32)
        v = np.empty(n, np.float32)
        ng = np.empty((n, 3), np.float32) if with_normals else None

        def work(s: slice) -> None:
            r = self._run(origins[s], directions[s], None if dists is None else dists[s])
            t[s], prim[s], u[s], v[s] = r[0], r[1], r[2], r[3]
            if ng is not None:
                ng[s] = r[4]

        if n:
            self.map_chunks(work, n)
        out = (t, prim, u, v)
        return out + (ng,) if with_normals else out


class Renderer:
    """Shades ray hits of one :class:`SceneMesh` (per-face lighting baked at construction)."""

    def __init__(self, mesh: SceneMesh, caster: RayCaster):
        self.mesh = mesh
        self.caster = caster
        self._scratch: dict[tuple[int, int], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        light = face_light(mesh.face_normals)
        self._light = np.append(light, np.float32(1.0))
        lit = mesh.corner_colors.astype(np.float32) * light[:, None, None]
        bg = np.asarray(BACKGROUND, np.float32)
        # face table with the background appended at index F (one gather per pixel)
        self._face_rgb = np.concatenate([np.clip(lit.mean(axis=1), 0, 255).astype(np.uint8),
                                         bg[None].astype(np.uint8)])
        self._vertex_mode = mesh.has_vertex_colors
        if self._vertex_mode:
            self._corner_lit = np.concatenate([lit, np.broadcast_to(bg, (1, 3, 3))]).astype(np.float32)
        self._textured = mesh.has_textures
        if self._textured:
            self._face_tex = np.append(mesh.face_texture, np.int32(-1))
            self._face_uv = np.concatenate([mesh.face_uv, np.zeros((1, 3, 2), np.float32)])
            self._tex_off = mesh.texture_offsets
            self._tex_w = mesh.texture_widths
            self._tex_h = mesh.texture_heights
            self._tex_buf = mesh.texture_buffer

    def _buffers(self, sl: slice) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-chunk origin / direction scratch arrays, reused across frames (no page faults)."""
        key = (sl.start, sl.stop)
        buf = self._scratch.get(key)
        if buf is None:
            n = sl.stop - sl.start
            buf = (np.empty((n, 3), np.float32), np.empty((n, 3), np.float32), np.empty(n, np.float32))
            if len(self._scratch) > 16:
                self._scratch.clear()
            self._scratch[key] = buf
        return buf

    # ------------------------------------------------------------------ shading
    def shade(self, prim: np.ndarray, u: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
        """Write uint8 RGB of hits ``prim`` (-1 = miss) with barycentrics (u, v) into ``out`` (N,3)."""
        nf = self.mesh.n_faces
        idx = np.where(prim >= 0, prim, nf)
        if self._vertex_mode:
            c = self._corner_lit[idx]
            w0 = (1.0 - u - v)[:, None]
            col = c[:, 0] * w0 + c[:, 1] * u[:, None] + c[:, 2] * v[:, None]
            np.clip(col, 0, 255, out=col)
            out[:] = col.astype(np.uint8)
        else:
            np.take(self._face_rgb, idx, axis=0, out=out)
        if self._textured:
            tex = self._face_tex[idx]
            sel = np.nonzero(tex >= 0)[0]
            if len(sel):
                self._shade_textured(idx[sel], tex[sel], u[sel], v[sel], sel, out)

    def _shade_textured(self, face, tex, u, v, sel, out) -> None:
        uv = self._face_uv[face]  # (n,3,2)
        w0 = 1.0 - u - v
        s = uv[:, 0, 0] * w0 + uv[:, 1, 0] * u + uv[:, 2, 0] * v
        t = uv[:, 0, 1] * w0 + uv[:, 1, 1] * u + uv[:, 2, 1] * v
        s = s - np.floor(s)
        t = t - np.floor(t)
        w = self._tex_w[tex]
        h = self._tex_h[tex]
        col = np.minimum((s * w).astype(np.int64), w - 1)
        row = np.minimum(((1.0 - t) * h).astype(np.int64), h - 1)
        texel = self._tex_buf[self._tex_off[tex] + row * w + col].astype(np.float32)
        texel *= self._light[face][:, None]
        out[sel] = texel.astype(np.uint8)

    # ------------------------------------------------------------------ images
    def cast_shaded(self, origin, flat_dirs: np.ndarray, heading: float, *, depth: bool = True):
        """Cast agent-frame rays (N,3) from ``origin`` rotated by ``heading``; returns
        (rgb uint8 (N,3), range float32 (N,) or None)."""
        n = flat_dirs.shape[0]
        c, s_ = math.cos(heading), math.sin(heading)
        o = np.asarray(origin, dtype=np.float32).reshape(1, 3)
        rgb = np.empty((n, 3), np.uint8)
        dep = np.empty(n, np.float32) if depth else None
        scene_run = self.caster._run
        # face-coloured meshes without depth need the face ids only (the same pixels as shade())
        prim_only = dep is None and not self._vertex_mode and not self._textured

        def work(sl: slice) -> None:
            d = flat_dirs[sl]
            orig, wd, tmp = self._buffers(sl)
            x, z = d[:, 0], d[:, 2]
            np.multiply(x, c, out=wd[:, 0])  # world = yaw_matrix(heading) @ d
            np.multiply(z, s_, out=tmp)
            wd[:, 0] += tmp
            wd[:, 1] = d[:, 1]
            np.multiply(z, c, out=wd[:, 2])
            np.multiply(x, s_, out=tmp)
            wd[:, 2] -= tmp
            orig[:] = o
            if prim_only:
                idx = self.caster._run_prim(orig, wd)
                np.take(self._face_rgb, np.where(idx >= 0, idx, self.mesh.n_faces), axis=0, out=rgb[sl])
                return
            t, prim, u, v, _ = scene_run(orig, wd, None)
            self.shade(prim, u, v, rgb[sl])
            if dep is not None:
                dep[sl] = t

        self.caster.map_chunks(work, n)
        return rgb, dep

    def render_rays(self, origin, agent_dirs: np.ndarray, heading: float, *, depth: bool = True):
        """Cast ``agent_dirs`` (H,W,3 agent frame) from ``origin`` rotated by ``heading``;
        returns (rgb uint8 (H,W,3), depth float32 (H,W) or None)."""
        h, w = agent_dirs.shape[:2]
        rgb, dep = self.cast_shaded(origin, agent_dirs.reshape(-1, 3), heading, depth=depth)
        return rgb.reshape(h, w, 3), (dep.reshape(h, w) if dep is not None else None)

    def render_erp(self, origin, heading: float, height: int, *, depth: bool = True,
                   sampling: str = "full"):
        """Heading-centred ERP. ``sampling="full"`` casts one ray per pixel centre; ``"cosine"``
        casts ``ceil(W·cos(lat))`` rays per row (the equator's angular spacing everywhere, ~36 %
        fewer rays) and gives each pixel its nearest ray along the row."""
        h = int(height)
        w = 2 * h
        if sampling == "full":
            return self.render_rays(origin, erp_ray_directions(w, h), heading, depth=depth)
        if sampling != "cosine":
            raise ValueError(f"unknown ERP sampling {sampling!r}; use 'full' or 'cosine'")
        dirs, index = cosine_erp_rays(w, h)
        rgb, dep = self.cast_shaded(origin, dirs, heading, depth=depth)
        return rgb[index].reshape(h, w, 3), (dep[index].reshape(h, w) if dep is not None else None)

    def render_perspective(self, origin, heading: float, hfov_deg: float, width: int, height: int,
                           *, depth: bool = True):
        return self.render_rays(origin, perspective_ray_directions(float(hfov_deg), int(width), int(height)),
                                heading, depth=depth)


@lru_cache(maxsize=8)
def cosine_erp_rays(width: int, height: int, min_per_row: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Rays of a latitude-adaptive ERP: row ``v`` gets ``ceil(W·cos(lat_v))`` evenly spaced rays (at
    least ``min_per_row``); returns (agent-frame unit dirs (M,3) float32, (H·W,) int index of the
    ray nearest in longitude to every pixel centre)."""
    lat = (0.5 - (np.arange(height) + 0.5) / height) * math.pi
    counts = np.clip(np.ceil(width * np.cos(lat) - 1e-9).astype(np.int64), min_per_row, width)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    dirs, index = [], np.empty((height, width), np.int64)
    u = np.arange(width)
    for v in range(height):
        k = int(counts[v])
        lon = ((np.arange(k) + 0.5) / k - 0.5) * 2 * math.pi
        dirs.append(lonlat_to_dir(lon, np.full(k, lat[v])))
        index[v] = starts[v] + np.minimum(((u + 0.5) / width * k).astype(np.int64), k - 1)
    out = np.ascontiguousarray(np.concatenate(dirs), dtype=np.float32)
    out.setflags(write=False)
    index = index.ravel()
    index.setflags(write=False)
    return out, index
