"""What an instruction can talk about: room types and landmarks of a scene.

From a procedural house's sidecar JSON (``sim/procgen.py``: rooms with type + polygon, objects
with label + colour + position) when there is one; for real scans without semantics the areas
alone (from ``routes/areas.py``) give generic words ("the hallway" for long narrow areas, "the
room" otherwise).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..fileio import read_json


@dataclass(frozen=True)
class Landmark:
    label: str
    colour: str | None
    position: tuple[float, float, float]
    room: str | None = None

    @property
    def phrase(self) -> str:
        return f"the {self.colour} {self.label}" if self.colour else f"the {self.label}"


@dataclass
class Room:
    id: str
    type: str
    polygon: np.ndarray  # (N, 2) x, z

    def contains(self, x: float, z: float) -> bool:
        return _point_in_polygon(x, z, self.polygon)


@dataclass
class Semantics:
    rooms: list[Room] = field(default_factory=list)
    landmarks: list[Landmark] = field(default_factory=list)

    @staticmethod
    def from_sidecar(path_or_data: str | Path | dict[str, Any]) -> Semantics:
        data = path_or_data if isinstance(path_or_data, dict) else read_json(path_or_data)
        rooms = [Room(str(r.get("id")), str(r.get("type", "room")), np.asarray(r["polygon"], dtype=np.float64))
                 for r in data.get("rooms", [])]
        lms = [Landmark(str(o["label"]), o.get("colour"), tuple(float(v) for v in o["position"]),
                        str(o.get("room")) if o.get("room") is not None else None)
               for o in data.get("objects", [])]
        return Semantics(rooms, lms)

    @staticmethod
    def for_scene(scene_path: str | Path) -> Semantics:
        """Sidecar ``<scene>.json`` next to the mesh when present, else empty semantics."""
        p = Path(scene_path)
        side = p.with_suffix(".json")
        return Semantics.from_sidecar(side) if side.is_file() else Semantics()

    @property
    def empty(self) -> bool:
        return not self.rooms and not self.landmarks

    def room_at(self, p: Sequence[float]) -> Room | None:
        for r in self.rooms:
            if r.contains(float(p[0]), float(p[2])):
                return r
        return None

    def room_type_at(self, p: Sequence[float]) -> str | None:
        r = self.room_at(p)
        return r.type if r else None

    def landmarks_near(self, p: Sequence[float], radius_m: float, *, same_room: bool = True) -> list[Landmark]:
        room = self.room_at(p) if same_room else None
        out = []
        for lm in self.landmarks:
            d = math.hypot(lm.position[0] - p[0], lm.position[2] - p[2])
            if d <= radius_m and (room is None or lm.room is None or lm.room == room.id):
                out.append((d, lm))
        return [lm for _, lm in sorted(out, key=lambda t: (t[0], t[1].label))]


def _point_in_polygon(x: float, z: float, poly: np.ndarray) -> bool:
    inside = False
    n = len(poly)
    for i in range(n):
        x0, z0 = poly[i]
        x1, z1 = poly[(i + 1) % n]
        if (z0 > z) != (z1 > z):
            xc = x0 + (z - z0) * (x1 - x0) / (z1 - z0)
            if x < xc:
                inside = not inside
    return inside


ROOM_WORDS = ("bedroom", "kitchen", "office", "bathroom", "living room", "hallway", "dining room",
              "laundry room", "study", "corridor", "closet", "room")


def room_phrase(room_type: str | None) -> str:
    return f"the {room_type.replace('_', ' ')}" if room_type else "the next room"
