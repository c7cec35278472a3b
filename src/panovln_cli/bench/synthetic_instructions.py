"""Template instructions for the synthetic benchmark, written from a house sidecar and a path.

:func:`describe_path` turns a route (the follower's dense locations and the shortest path's corner
waypoints) through a procedural house (``sim/procgen.py`` sidecar) into an R2R-style instruction:
the start room, turns at corners (left / right / bear / turn around), doors passed and the rooms
entered in order, landmarks passed on the way, and where to stop (next to a landmark near the
goal, or by the room). Wording varies with the ``rng``; the same rng state gives the same text.
:func:`build_vocab` / :func:`encode` give the R2R-CE ``instruction_vocab`` and padded tokens.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from typing import Any

import numpy as np

INSTRUCTION_TOKEN_LEN = 200  # R2R-CE pads instruction_tokens to 200
PAD, UNK = "<pad>", "<unk>"
PASS_DISTANCE_M = 1.0  # a landmark is "passed" when the path comes this close to its side
GOAL_LANDMARK_M = 1.6  # "stop next to X" when the goal is this close to X's side
BEAR_DEG, TURN_DEG, AROUND_DEG = 35.0, 60.0, 135.0
MERGE_TURNS_M = 1.5  # close corners merge when they cancel (a jog) or make one turn together
START_CORNER_M = 0.75  # corners this close to the start are part of the initial turn


# ---------------------------------------------------------------- geometry on the sidecar
def point_in_polygon(x: float, z: float, poly: Sequence[Sequence[float]]) -> bool:
    inside = False
    n = len(poly)
    for i in range(n):
        x0, z0 = poly[i]
        x1, z1 = poly[(i + 1) % n]
        if (z0 > z) != (z1 > z) and x < x0 + (z - z0) * (x1 - x0) / (z1 - z0):
            inside = not inside
    return inside


def room_at(sidecar: dict, p: Sequence[float]) -> int | None:
    for r in sidecar["rooms"]:
        if point_in_polygon(float(p[0]), float(p[2]), r["polygon"]):
            return int(r["id"])
    return None


def _heading(a: Sequence[float], b: Sequence[float]) -> float:
    """Heading (left positive, 0 = -Z) of the direction a -> b."""
    return math.atan2(-(float(b[0]) - float(a[0])), -(float(b[2]) - float(a[2])))


def _wrap(a: float) -> float:
    return math.remainder(a, 2 * math.pi)


def _object_gap(o: dict, p: Sequence[float]) -> float:
    """Distance in the floor plane from ``p`` to the side of the object's box."""
    dx = max(abs(float(p[0]) - o["position"][0]) - o["size"][0] / 2, 0.0)
    dz = max(abs(float(p[2]) - o["position"][2]) - o["size"][2] / 2, 0.0)
    return math.hypot(dx, dz)


def object_phrase(o: dict) -> str:
    label, colour = o["label"], o["colour"]
    if label == "plant":
        return f"the plant in the {colour} pot"
    if label == "tv":
        return f"the TV on the {colour} stand"
    return f"the {colour} {label}"


# ---------------------------------------------------------------- events along the route
def route_events(sidecar: dict, locations: Sequence[Sequence[float]], corners: Sequence[Sequence[float]],
                 start_heading: float) -> dict[str, Any]:
    """What happens along the route, in order: turns, room changes (with their doors), landmarks."""
    locs = np.asarray(locations, dtype=np.float64)
    rooms_by_id = {r["id"]: r for r in sidecar["rooms"]}
    seq: list[int | None] = [room_at(sidecar, p) for p in locs]
    last = next((r for r in seq if r is not None), None)
    for i, r in enumerate(seq):  # inside a wall or door gap: still the previous room
        if r is None:
            seq[i] = last
        last = seq[i]
    events: list[tuple[int, int, str, Any]] = []  # (index, priority, kind, payload)
    for i in range(1, len(seq)):
        if seq[i] != seq[i - 1] and seq[i] is not None and seq[i - 1] is not None:
            a, b = seq[i - 1], seq[i]
            cands = [d for d in sidecar["doors"] if set(d["rooms"]) == {a, b}]
            door = min(cands, key=lambda d: math.hypot(d["position"][0] - locs[i][0], d["position"][2] - locs[i][2]),
                       default=None)
            events.append((i, 1, "enter", (a, b, door["kind"] if door else "opening")))
    # turns at corners; corners right at the start fold into the initial turn, and close corners
    # merge when they cancel (a jog) or add up to one turn (two small bends)
    pts = [np.asarray(c, dtype=np.float64) for c in corners]
    k0 = 1
    while k0 < len(pts) - 1 and np.hypot(*(pts[k0] - pts[0])[[0, 2]]) < START_CORNER_M:
        k0 += 1
    first_heading = _heading(pts[0], pts[k0]) if len(pts) >= 2 else start_heading
    initial = math.degrees(_wrap(first_heading - start_heading))
    turns: list[list] = []  # [position, angle]
    prev = pts[0]
    for k in range(k0, len(pts) - 1):
        ang = math.degrees(_wrap(_heading(pts[k], pts[k + 1]) - _heading(prev, pts[k])))
        turns.append([pts[k], ang])
        prev = pts[k]
    merged: list[list] = []
    for t in turns:
        if merged:
            last_t = merged[-1]
            close = np.hypot(*(t[0] - last_t[0])[[0, 2]]) < MERGE_TURNS_M
            if close and (np.sign(t[1]) != np.sign(last_t[1]) or abs(t[1] + last_t[1]) < TURN_DEG):
                last_t[1] += t[1]
                continue
        merged.append(list(t))
    for pos, ang in merged:
        if abs(ang) >= BEAR_DEG:
            idx = int(np.argmin(np.hypot(locs[:, 0] - pos[0], locs[:, 2] - pos[2])))
            events.append((idx, 0, "turn", ang))
    # landmarks passed on the way (not those by the goal, which describe the stop)
    goal = locs[-1]
    passed = []
    for o in sidecar["objects"]:
        gaps = np.array([_object_gap(o, p) for p in locs])
        i = int(np.argmin(gaps))
        if (gaps[i] <= PASS_DISTANCE_M and _object_gap(o, goal) > 2.5 and 2 <= i < len(locs) - 3
                and seq[i] == o["room"]):  # seen from the room it stands in, not through a wall
            passed.append((gaps[i], i, o))
    passed.sort(key=lambda t: (t[0], t[1]))
    seen_labels: set[str] = set()
    for _gap, i, o in passed:
        if o["label"] in seen_labels or len(seen_labels) >= 2:
            continue
        seen_labels.add(o["label"])
        events.append((i, 2, "pass", o))
    events.sort(key=lambda e: (e[0], e[1]))
    goal_room = seq[-1]
    near = sorted((o for o in sidecar["objects"] if o["room"] == goal_room), key=lambda o: _object_gap(o, goal))
    doors = sorted((d for d in sidecar["doors"] if goal_room in d["rooms"]),
                   key=lambda d: math.hypot(d["position"][0] - goal[0], d["position"][2] - goal[2]))
    near_door = None
    if doors and math.hypot(doors[0]["position"][0] - goal[0], doors[0]["position"][2] - goal[2]) < 1.2:
        other = [r for r in doors[0]["rooms"] if r != goal_room]
        near_door = rooms_by_id[other[0]]["type"] if other else None
    return {"start_room": rooms_by_id.get(seq[0], {}).get("type") if seq[0] is not None else None,
            "goal_room": rooms_by_id.get(goal_room, {}).get("type") if goal_room is not None else None,
            "rooms": [rooms_by_id[r]["type"] for r in seq if r is not None],
            "room_ids": _compress([r for r in seq if r is not None]),
            "initial_turn_deg": initial, "events": events,
            "goal_object": near[0] if near and _object_gap(near[0], goal) <= GOAL_LANDMARK_M else None,
            "goal_room_object": near[0] if near else None, "goal_near_door": near_door}


def _compress(xs: list) -> list:
    out: list = []
    for x in xs:
        if not out or out[-1] != x:
            out.append(x)
    return out


# ---------------------------------------------------------------- wording
def _pick(rng: np.random.Generator, options: Sequence[str]) -> str:
    return options[int(rng.integers(len(options)))]


def _turn_phrase(ang: float, rng: np.random.Generator) -> str:
    side = "left" if ang > 0 else "right"
    a = abs(ang)
    if a >= AROUND_DEG:
        return _pick(rng, ("turn around", "turn back", "make a U-turn"))
    if a >= TURN_DEG:
        return _pick(rng, (f"turn {side}", f"take a {side}", f"make a {side} turn", f"go {side}"))
    return _pick(rng, (f"bear {side}", f"veer {side}", f"turn slightly {side}"))


def _room(name: str) -> str:
    return f"the {name}"


def describe_path(sidecar: dict, locations: Sequence[Sequence[float]], corners: Sequence[Sequence[float]],
                  start_heading: float, rng: np.random.Generator) -> str:
    """An instruction for walking ``locations`` (follower output) through the house of ``sidecar``."""
    ev = route_events(sidecar, locations, corners, start_heading)
    clauses: list[str] = []
    start = ev["start_room"]
    rooms_by_id = {r["id"]: r for r in sidecar["rooms"]}
    prefix = None
    if start and rng.random() < 0.35:
        prefix = _pick(rng, (f"You are in {_room(start)}. ", f"Starting in {_room(start)}, "))
    init = ev["initial_turn_deg"]
    if abs(init) >= 45:
        clauses.append(_turn_phrase(init if abs(init) < AROUND_DEG else 180.0, rng))
    elif rng.random() < 0.5:
        clauses.append(_pick(rng, ("walk forward", "go straight ahead", "head forward")))
    left_start = False
    for _i, _p, kind, payload in ev["events"]:
        if kind == "turn":
            clauses.append(_turn_phrase(payload, rng))
        elif kind == "pass":
            ph = object_phrase(payload)
            clauses.append(_pick(rng, (f"walk past {ph}", f"go past {ph}", f"pass {ph}", f"continue past {ph}")))
        elif kind == "enter":
            a, b, door = payload
            ta, tb = rooms_by_id[a]["type"], rooms_by_id[b]["type"]
            if (not left_start and start and ta == start and start != "hallway" and rng.random() < 0.5
                    and door == "door"):
                clauses.append(_pick(rng, (f"leave {_room(ta)} through the door", f"exit {_room(ta)}",
                                           f"walk out of {_room(ta)}")))
                left_start = True
                if tb == "hallway":
                    clauses.append(_pick(rng, ("go into the hallway", "step into the hallway")))
                    continue
            left_start = True
            if tb == "hallway" and ta == "hallway":
                clauses.append(_pick(rng, ("continue along the hallway", "keep going down the corridor",
                                           "carry on through the hallway")))
            elif tb == "hallway":
                clauses.append(_pick(rng, ("go out into the hallway", "walk into the hallway",
                                           "step out into the corridor")))
            elif door == "door":
                clauses.append(_pick(rng, (f"go through the door into {_room(tb)}", f"enter {_room(tb)}",
                                           f"walk into {_room(tb)}", f"go through the doorway to {_room(tb)}")))
            else:
                clauses.append(_pick(rng, (f"enter {_room(tb)}", f"walk into {_room(tb)}")))
    if (not ev["room_ids"] or len(ev["room_ids"]) == 1) and ev["goal_room"]:
        clauses.append(_pick(rng, (f"walk across {_room(ev['goal_room'])}", f"cross {_room(ev['goal_room'])}")))
    goal_obj, room_obj, goal_room = ev["goal_object"], ev["goal_room_object"], ev["goal_room"]
    if goal_obj is not None:
        ph = object_phrase(goal_obj)
        clauses.append(_pick(rng, (f"stop next to {ph}", f"wait beside {ph}", f"stop when you reach {ph}",
                                   f"stop in front of {ph}")))
    elif ev["goal_near_door"] and goal_room:
        other = ev["goal_near_door"]
        if other == goal_room:
            clauses.append(_pick(rng, (f"stop at the doorway of {_room(goal_room)}", "wait by the door")))
        else:
            clauses.append(_pick(rng, (f"stop in {_room(goal_room)} by the door to {_room(other)}",
                                       f"wait just inside {_room(goal_room)}, next to the door to {_room(other)}")))
    elif room_obj is not None and goal_room:
        clauses.append(_pick(rng, (f"stop in {_room(goal_room)} near {object_phrase(room_obj)}",
                                   f"wait in {_room(goal_room)} close to {object_phrase(room_obj)}")))
    elif goal_room:
        clauses.append(_pick(rng, (f"stop in the middle of {_room(goal_room)}", f"wait in {_room(goal_room)}")))
    else:
        clauses.append("stop")
    text = _join(clauses, rng)
    if prefix is None:
        return text
    return prefix + (text if prefix.endswith(". ") else text[0].lower() + text[1:])


def _join(clauses: list[str], rng: np.random.Generator) -> str:
    sentences: list[str] = []
    i = 0
    while i < len(clauses):
        n = 1 if i == len(clauses) - 1 else int(rng.integers(1, 3))
        part = clauses[i:i + n]
        if len(part) == 2:
            s = part[0] + _pick(rng, (" and ", ", then ", ", ")) + part[1]
        else:
            s = part[0]
        sentences.append(s[0].upper() + s[1:])
        i += n
    return ". ".join(sentences) + "."


# ---------------------------------------------------------------- tokens (R2R-CE style)
_TOKEN = re.compile(r"[a-z0-9]+(?:-[a-z0-9]+)*|\.")


def tokenize(text: str) -> list[str]:
    """Lower-case words (hyphenated kept whole) and full stops; other punctuation dropped."""
    return _TOKEN.findall(text.lower())


def build_vocab(texts: Sequence[str]) -> dict[str, Any]:
    """An R2R-CE-shaped ``instruction_vocab`` (``<pad>`` = 0, ``<unk>`` = 1, words sorted)."""
    words = sorted({t for s in texts for t in tokenize(s)})
    itos = [PAD, UNK, *words]
    stoi = {w: i for i, w in enumerate(itos)}
    return {"word_list": itos, "word2idx_dict": stoi, "itos": itos, "stoi": stoi, "num_vocab": len(itos),
            "UNK_INDEX": 1, "PAD_INDEX": 0}


def encode(text: str, vocab: dict[str, Any], length: int = INSTRUCTION_TOKEN_LEN) -> list[int]:
    stoi = vocab["stoi"]
    ids = [stoi.get(t, vocab["UNK_INDEX"]) for t in tokenize(text)][:length]
    return ids + [vocab["PAD_INDEX"]] * (length - len(ids))
