"""Procedural houses: seeded multi-room floor plans with doors, coloured rooms and landmark objects.

``generate_house(seed, min_area_m2, max_area_m2)`` returns a :class:`House` (semantics + meshes);
``write_house(house, out_dir, name)`` writes ``name.glb`` (Y up, habitat frame, DESIGN §3: floor at
``y = 0``, metres) and the JSON sidecar ``name.json``. Houses have corridors (``hallway`` rooms)
with T and cross junctions, rooms of distinct types with their own wall colour and floor pattern,
walls 12 cm thick and 2.6–3.0 m high, door gaps ≥ 0.9 m wide with a wooden frame and a lintel,
ceilings, and labelled furniture built from coloured boxes/cylinders. Every room is reachable
from every other by an agent of radius 0.1 m (checked on a 5 cm grid; objects that would cut
the floor apart are dropped). The same seed and arguments give byte-identical files.

Sidecar schema (``version`` 1), all coordinates world metres, ``[x, z]`` polygons seen from above::

    {"version": 1, "generator": "panovln-procgen/2", "scene": "house_000.glb", "seed": 7,
     "area_m2": 84.2, "wall_height": 2.75, "wall_thickness": 0.12, "door_height": 2.1,
     "rooms":   [{"id": 0, "type": "hallway", "name": "hallway", "polygon": [[x, z], ...4],
                  "floor_y": 0.0, "area_m2": 12.1, "centre": [x, 0, z],
                  "colour": {"wall": [r, g, b], "floor": [r, g, b], "floor_pattern": "tiles"},
                  "doors": [door ids]}, ...],
     "doors":   [{"id": 0, "rooms": [a, b], "position": [x, 0, z], "width": 0.95,
                  "axis": "x"|"z", "kind": "door"|"opening"}, ...],
     "objects": [{"id": 0, "label": "sofa", "colour": "red", "room": 3,
                  "position": [x, y, z], "size": [sx, sy, sz], "yaw": 1.5708}, ...],
     "junctions": [{"room": 0, "exits": 3, "doors": [...]}, ...],
     "bounds":  {"min": [x, y, z], "max": [x, y, z]}}

Room ``polygon`` is the room's rectangle up to the wall centre lines (counter-clockwise seen from
+Y). A door's ``position`` is the centre of its gap on the floor; ``axis`` is the direction the
wall runs (``"x"``: a wall of constant ``z``). An object's ``position`` is the centre of its
axis-aligned bounding box, ``size`` that box's extents and ``yaw`` the heading of its front
(rotation about +Y of the local ``+z``). ``junctions`` lists hallways with their exit counts.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DataError
from .procgen_layout import Layout, Rect, add_extra_doors, is_connected, make_layout
from .procgen_mesh import DOOR_HEIGHT_M, WALL_THICKNESS_M, exterior_walls, room_structure
from .procgen_objects import CATALOGUE, ROOM_OBJECTS, build_object

SIDECAR_VERSION = 1
GENERATOR = "panovln-procgen/2"
WALL_HEIGHT_M = (2.6, 3.0)
AREA_LIMITS_M2 = (10.0, 300.0)
CHECK_CELL_M = 0.05
CHECK_CLEARANCE_M = 0.15  # agent radius 0.1 m + margin
DOOR_ZONE_M = 1.1  # no furniture this deep in front of a door

# room type -> (wall colour, floor colour, floor pattern)
ROOM_STYLES: dict[str, tuple[tuple[int, int, int], tuple[int, int, int], str]] = {
    "hallway": ((228, 226, 215), (175, 105, 75), "tiles"),
    "living room": ((236, 218, 185), (140, 95, 55), "planks"),
    "kitchen": ((246, 234, 150), (215, 215, 215), "tiles"),
    "bathroom": ((150, 215, 228), (235, 240, 245), "small tiles"),
    "bedroom": ((190, 175, 228), (150, 160, 185), "carpet"),
    "office": ((175, 208, 170), (90, 90, 98), "carpet"),
    "dining room": ((242, 190, 165), (100, 66, 40), "planks"),
    "laundry room": ((205, 205, 210), (160, 160, 165), "small tiles"),
}
_OTHER_TYPES = ("bedroom", "office", "bedroom", "dining room", "bathroom", "bedroom", "laundry room",
                "office", "bedroom", "dining room")


@dataclass
class HouseObject:
    id: int
    label: str
    colour: str
    room: int
    footprint: tuple[float, float, float, float]  # world x0, z0, x1, z1
    height: float
    yaw: float
    size_local: tuple[float, float, float]  # (w along the wall, d depth, h)


@dataclass
class House:
    seed: int
    layout: Layout
    wall_height: float
    objects: list[HouseObject] = field(default_factory=list)
    meshes: dict[str, list] = field(default_factory=dict)  # node name -> parts
    sidecar: dict[str, Any] = field(default_factory=dict)

    @property
    def area_m2(self) -> float:
        return float(sum(r.rect.area for r in self.layout.rooms))


# ---------------------------------------------------------------- room types
def _assign_types(lay: Layout, rng: np.random.Generator) -> None:
    degree = {r.id: 0 for r in lay.rooms}
    for d in lay.doors:
        for k in d.rooms:
            degree[k] += 1
    for r in lay.rooms:
        if r.corridor:
            r.type = "hallway"
    rooms = sorted((r for r in lay.rooms if not r.corridor), key=lambda r: -r.rect.area)
    if not rooms:
        return
    rooms[0].type = "living room"
    rest = rooms[1:]
    if rest:
        leaves = [r for r in rest if degree[r.id] == 1] or rest
        bath = min(leaves, key=lambda r: r.rect.area)
        bath.type = "bathroom"
        rest = [r for r in rest if r is not bath]
    if rest:
        rest[0].type = "kitchen"
        others = list(_OTHER_TYPES)
        k0 = int(rng.integers(0, 2))
        for i, r in enumerate(rest[1:]):
            r.type = others[(k0 + i) % len(others)]


def _jitter(rgb, rng: np.random.Generator, amount: float = 0.06) -> list[int]:
    f = 1.0 + rng.uniform(-amount, amount, size=3)
    return [int(np.clip(round(c * s), 0, 255)) for c, s in zip(rgb, f)]


# ---------------------------------------------------------------- free-space check
class _Grid:
    """Walkable cells of the plan at 5 cm (walls, door gaps, furniture) for connectivity checks."""

    def __init__(self, lay: Layout):
        fp = lay.footprint
        self.ox, self.oz = fp.x0, fp.z0
        self.shape = (int(np.ceil(fp.d / CHECK_CELL_M)) + 1, int(np.ceil(fp.w / CHECK_CELL_M)) + 1)
        self.free = np.zeros(self.shape, dtype=bool)
        t = WALL_THICKNESS_M / 2
        for r in lay.rooms:
            self._set(r.rect.x0 + t, r.rect.z0 + t, r.rect.x1 - t, r.rect.z1 - t, True)
        for d in lay.doors:
            a, b = d.interval
            if d.axis == "x":
                self._set(a, d.line - t - 0.01, b, d.line + t + 0.01, True)
            else:
                self._set(d.line - t - 0.01, a, d.line + t + 0.01, b, True)
        self.lay = lay

    def _idx(self, x: float, z: float) -> tuple[int, int]:
        return int(round((z - self.oz) / CHECK_CELL_M)), int(round((x - self.ox) / CHECK_CELL_M))

    def _set(self, x0, z0, x1, z1, value: bool, arr: np.ndarray | None = None) -> None:
        arr = self.free if arr is None else arr
        r0, c0 = self._idx(x0, z0)
        r1, c1 = self._idx(x1, z1)
        arr[max(r0, 0):max(r1, 0), max(c0, 0):max(c1, 0)] = value

    def connected_with(self, footprints: list[tuple[float, float, float, float]]) -> bool:
        from scipy import ndimage

        free = self.free.copy()
        for fx0, fz0, fx1, fz1 in footprints:
            self._set(fx0, fz0, fx1, fz1, False, free)
        clear = ndimage.distance_transform_edt(free) * CHECK_CELL_M > CHECK_CLEARANCE_M
        lab, n = ndimage.label(clear)
        if n == 0:
            return False
        probes = set()
        for d in self.lay.doors:
            x, z = d.position_xz
            r, c = self._idx(x, z)
            win = lab[max(r - 2, 0):r + 3, max(c - 2, 0):c + 3]
            ids = set(win[win > 0].ravel().tolist())
            if not ids:
                return False
            probes.add(min(ids))
        main = probes.pop() if probes else int(np.bincount(lab.ravel())[1:].argmax() + 1)
        if probes - {main}:
            return False
        for room in self.lay.rooms:  # every room keeps floor in the main component
            rr = room.rect
            r0, c0 = self._idx(rr.x0, rr.z0)
            r1, c1 = self._idx(rr.x1, rr.z1)
            if not (lab[r0:r1, c0:c1] == main).any():
                return False
        return True


# ---------------------------------------------------------------- furniture
def _place_objects(lay: Layout, rng: np.random.Generator, grid: _Grid) -> list[HouseObject]:
    t = WALL_THICKNESS_M / 2
    objs: list[HouseObject] = []
    taken: list[tuple[float, float, float, float]] = []

    def overlaps(a, b, gap=0.05):
        return not (a[2] + gap <= b[0] or b[2] + gap <= a[0] or a[3] + gap <= b[1] or b[3] + gap <= a[1])

    for room in lay.rooms:
        r = room.rect
        inner = (r.x0 + t, r.z0 + t, r.x1 - t, r.z1 - t)
        zones = []
        for d in lay.doors:
            if room.id not in d.rooms:
                continue
            a, b = d.interval
            if d.axis == "x":
                zones.append((a - 0.35, d.line - DOOR_ZONE_M, b + 0.35, d.line + DOOR_ZONE_M))
            else:
                zones.append((d.line - DOOR_ZONE_M, a - 0.35, d.line + DOOR_ZONE_M, b + 0.35))
        must, pool, n_opt = ROOM_OBJECTS.get(room.type, ((), (), 0))
        n_opt = min(n_opt, max(0, int(r.area // 6)))
        opts = list(rng.permutation(pool))[: int(rng.integers((n_opt + 1) // 2, n_opt + 1))] if pool and n_opt else []
        for label in [*must, *opts]:
            kind = CATALOGUE[label]
            w, d, h = (float(np.round(rng.uniform(*rg), 2)) for rg in kind.size)
            colour = kind.colours[int(rng.integers(len(kind.colours)))]
            for _try in range(40):
                if kind.placement == "centre" and min(r.w, r.d) >= 2.8 and _try < 20:
                    cx = (r.x0 + r.x1) / 2 + rng.uniform(-0.4, 0.4)
                    cz = (r.z0 + r.z1) / 2 + rng.uniform(-0.4, 0.4)
                    yaw = 0.0 if r.w >= r.d else np.pi / 2
                    hx, hz = (w / 2, d / 2) if yaw == 0.0 else (d / 2, w / 2)
                else:
                    side = int(rng.integers(4))
                    lo, hi = (inner[0], inner[2]) if side < 2 else (inner[1], inner[3])
                    if hi - lo < w + 0.1:
                        continue
                    s = rng.uniform(lo + w / 2 + 0.05, hi - w / 2 - 0.05)
                    if side == 0:
                        cx, cz, yaw, hx, hz = s, inner[1] + d / 2 + 0.01, 0.0, w / 2, d / 2
                    elif side == 1:
                        cx, cz, yaw, hx, hz = s, inner[3] - d / 2 - 0.01, np.pi, w / 2, d / 2
                    elif side == 2:
                        cx, cz, yaw, hx, hz = inner[0] + d / 2 + 0.01, s, np.pi / 2, d / 2, w / 2
                    else:
                        cx, cz, yaw, hx, hz = inner[2] - d / 2 - 0.01, s, -np.pi / 2, d / 2, w / 2
                fp = (round(cx - hx, 4), round(cz - hz, 4), round(cx + hx, 4), round(cz + hz, 4))
                if fp[0] < inner[0] or fp[1] < inner[1] or fp[2] > inner[2] or fp[3] > inner[3]:
                    continue
                if any(overlaps(fp, z, 0.0) for z in zones) or any(overlaps(fp, o) for o in taken):
                    continue
                if not grid.connected_with([*taken, fp]):
                    continue
                taken.append(fp)
                objs.append(HouseObject(len(objs), label, colour, room.id, fp, h, float(yaw), (w, d, h)))
                break
    return objs


# ---------------------------------------------------------------- the house
def generate_house(seed: int, min_area_m2: float = 60.0, max_area_m2: float = 160.0, *,
                   ceiling: bool = True, furniture: bool = True) -> House:
    """A connected, furnished house of ``min_area_m2..max_area_m2`` (within 10–300 m²)."""
    lo, hi = float(min_area_m2), float(max_area_m2)
    if not (AREA_LIMITS_M2[0] <= lo <= hi <= AREA_LIMITS_M2[1]):
        raise DataError(f"house area range {lo}..{hi} m² is outside {AREA_LIMITS_M2[0]:g}..{AREA_LIMITS_M2[1]:g} m²",
                        where="bench.min_house_area_m2 / bench.max_house_area_m2",
                        fix="choose 10 <= min <= max <= 300")
    for attempt in range(50):
        rng = np.random.default_rng([int(seed), attempt])
        area = float(rng.uniform(lo, hi))
        lay = make_layout(rng, area)
        _assign_types(lay, rng)
        add_extra_doors(lay, rng)
        if not is_connected(lay):
            continue
        grid = _Grid(lay)
        if not grid.connected_with([]):
            continue
        break
    else:  # pragma: no cover - never observed
        raise DataError(f"could not generate a connected house for seed {seed}", fix="try another seed")
    height = float(np.round(rng.uniform(*WALL_HEIGHT_M), 2))
    house = House(int(seed), lay, height)
    house.objects = _place_objects(lay, rng, grid) if furniture else []
    styles = {}
    for room in lay.rooms:
        wall, floor, pattern = ROOM_STYLES[room.type]
        styles[room.id] = (_jitter(wall, rng), _jitter(floor, rng), pattern)
        house.meshes[f"room_{room.id:02d}_{room.type.replace(' ', '_')}"] = room_structure(
            lay, room.id, styles[room.id][0], styles[room.id][1], pattern, height, rng, ceiling=ceiling)
    house.meshes["exterior"] = exterior_walls(lay.footprint, height)
    for o in house.objects:
        cx, cz = (o.footprint[0] + o.footprint[2]) / 2, (o.footprint[1] + o.footprint[3]) / 2
        house.meshes[f"object_{o.id:02d}_{o.label.replace(' ', '_')}"] = build_object(
            o.label, o.size_local, o.colour, rng, o.yaw, (cx, cz))
    house.sidecar = _sidecar(house, styles)
    return house


def _r(v: float) -> float:
    return round(float(v), 4)


def _sidecar(house: House, styles: dict) -> dict[str, Any]:
    lay = house.layout
    fp: Rect = lay.footprint
    t = WALL_THICKNESS_M / 2
    room_doors = {r.id: [d.id for d in lay.doors if r.id in d.rooms] for r in lay.rooms}
    rooms = []
    for r in lay.rooms:
        cx, cz = r.rect.centre
        rooms.append({"id": r.id, "type": r.type, "name": r.type,
                      "polygon": [[_r(x), _r(z)] for x, z in r.rect.polygon()], "floor_y": 0.0,
                      "area_m2": _r(r.rect.area), "centre": [_r(cx), 0.0, _r(cz)],
                      "colour": {"wall": styles[r.id][0], "floor": styles[r.id][1], "floor_pattern": styles[r.id][2]},
                      "doors": room_doors[r.id]})
    doors = [{"id": d.id, "rooms": list(d.rooms), "position": [_r(d.position_xz[0]), 0.0, _r(d.position_xz[1])],
              "width": _r(d.width), "axis": d.axis, "kind": d.kind} for d in lay.doors]
    objects = []
    for o in house.objects:
        x0, z0, x1, z1 = o.footprint
        objects.append({"id": o.id, "label": o.label, "colour": o.colour, "room": o.room,
                        "position": [_r((x0 + x1) / 2), _r(o.height / 2), _r((z0 + z1) / 2)],
                        "size": [_r(x1 - x0), _r(o.height), _r(z1 - z0)], "yaw": _r(o.yaw)})
    junctions = [{"room": r.id, "exits": len(room_doors[r.id]), "doors": room_doors[r.id]}
                 for r in lay.rooms if r.corridor]
    return {"version": SIDECAR_VERSION, "generator": GENERATOR, "scene": "", "seed": house.seed,
            "area_m2": _r(house.area_m2), "wall_height": house.wall_height, "wall_thickness": WALL_THICKNESS_M,
            "door_height": DOOR_HEIGHT_M, "rooms": rooms, "doors": doors, "objects": objects,
            "junctions": junctions,
            "bounds": {"min": [_r(fp.x0 - t), -0.05, _r(fp.z0 - t)],
                       "max": [_r(fp.x1 + t), _r(house.wall_height + 0.05), _r(fp.z1 + t)]}}


def house_scene(house: House):
    """A ``trimesh.Scene`` with one named node per room structure, the exterior and each object."""
    import trimesh

    scene = trimesh.Scene()
    for name, parts in house.meshes.items():
        mesh = trimesh.util.concatenate(parts)
        scene.add_geometry(mesh, node_name=name, geom_name=name)
    return scene


def write_house(house: House, out_dir: str | Path, name: str, *, extra: dict | None = None) -> tuple[Path, Path]:
    """Write ``out_dir/name.glb`` and ``out_dir/name.json`` atomically; returns both paths."""
    from ..fileio import atomic_write_bytes, atomic_write_json

    out = Path(out_dir)
    glb = out / f"{name}.glb"
    data = house_scene(house).export(file_type="glb")
    atomic_write_bytes(glb, data)
    side = dict(house.sidecar, scene=glb.name)
    if extra:
        side.update(extra)
    sidecar = atomic_write_json(out / f"{name}.json", side)
    return glb, sidecar


def load_sidecar(path: str | Path) -> dict[str, Any]:
    """Read a house sidecar (``.json`` beside the ``.glb``; a ``.glb`` path is accepted too)."""
    from ..fileio import read_json

    p = Path(path)
    if p.suffix == ".glb":
        p = p.with_suffix(".json")
    data = read_json(p)
    if not isinstance(data, dict) or data.get("version") != SIDECAR_VERSION:
        raise DataError(f"not a version-{SIDECAR_VERSION} house sidecar", where=str(p),
                        fix="regenerate the house with 'panovln build-data --synthetic-bench'")
    for key in ("rooms", "doors", "objects"):
        if not isinstance(data.get(key), list):
            raise DataError(f"house sidecar has no '{key}' list", where=f"{p}: {key}",
                            fix="regenerate the house with 'panovln build-data --synthetic-bench'")
    return data
