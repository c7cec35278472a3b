"""Shared fixture: a corridor with three rooms (hallway, bedroom, kitchen, office) and a route."""

import math

import numpy as np
import pytest

from panovln_cli.actions import FORWARD, RIGHT, STOP
from panovln_cli.instructions.context import RouteContext
from panovln_cli.instructions.segments import RouteTrace, split_route
from panovln_cli.instructions.semantics import Semantics
from panovln_cli.routes.areas import segment_areas
from panovln_cli.routes.branching import GridFrame, find_branching_points

CELL = 0.05


def _house():
    rows, cols = int(10 / CELL), int(12 / CELL)
    mask = np.zeros((rows, cols), bool)

    def box(z0, z1, x0, x1):
        mask[int(round(z0 / CELL)):int(round(z1 / CELL)), int(round(x0 / CELL)):int(round(x1 / CELL))] = True

    box(4.4, 5.6, 0.5, 11.5)
    box(0.5, 4.3, 1.0, 5.0)
    box(0.5, 4.3, 6.0, 10.0)
    box(5.7, 9.5, 3.0, 9.0)
    box(4.3, 4.4, 2.5, 3.5)
    box(4.3, 4.4, 7.5, 8.5)
    box(5.6, 5.7, 5.5, 6.5)
    sidecar = {
        "rooms": [
            {"id": "r0", "type": "hallway", "polygon": [[0.5, 4.35], [0.5, 5.65], [11.5, 5.65], [11.5, 4.35]]},
            {"id": "r1", "type": "bedroom", "polygon": [[1.0, 0.5], [1.0, 4.35], [5.0, 4.35], [5.0, 0.5]]},
            {"id": "r2", "type": "kitchen", "polygon": [[6.0, 0.5], [6.0, 4.35], [10.0, 4.35], [10.0, 0.5]]},
            {"id": "r3", "type": "office", "polygon": [[3.0, 5.65], [3.0, 9.5], [9.0, 9.5], [9.0, 5.65]]},
        ],
        "objects": [
            {"label": "desk", "colour": "brown", "room": "r3", "position": [6.3, 0.0, 8.6]},
            {"label": "bed", "colour": "blue", "room": "r1", "position": [2.0, 0.0, 2.0]},
        ],
    }
    return mask, Semantics.from_sidecar(sidecar)


def _walk(start, heading, actions):
    locs = [np.array(start, float)]
    h = heading
    heads = [h]
    for a in actions:
        p = locs[-1].copy()
        if a == FORWARD:
            p += 0.25 * np.array([-math.sin(h), 0.0, -math.cos(h)])
        elif a == RIGHT:
            h -= math.radians(15)
        elif a == 2:
            h += math.radians(15)
        locs.append(p)
        heads.append(h)
    return np.array(locs), np.array(heads)


@pytest.fixture
def ctx():
    mask, sem = _house()
    am = segment_areas(mask, CELL)
    frame = GridFrame((0.0, 0.0), CELL)
    actions = [FORWARD] * 21 + [RIGHT] * 6 + [FORWARD] * 12 + [STOP]
    locs, heads = _walk([0.8, 0.0, 5.0], -math.pi / 2, actions)
    trace = RouteTrace(locs, heads, actions)
    bps = find_branching_points(am, frame, locs, mask=mask)
    segs = split_route(trace, bps)
    return RouteContext(trace, segs, am, frame, sem)


