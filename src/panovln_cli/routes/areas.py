"""Divide the walkable space of any scene into connected areas (rooms, corridors) from the grid alone.

Works on any top-down walkability mask (embedded mesh grid, habitat's ``get_topdown_view``), so it
applies to MP3D/HM3D meshes, not only to procedural houses. Method (constriction-based):

1. ``D`` = Euclidean distance (m) of every walkable cell to the nearest non-walkable one.
2. Seeds = local maxima of ``D`` (plateaus merged) above ``min_seed_clearance_m``.
3. Marker-based watershed of ``-D`` (scikit-image) grows one region per seed over the walkable cells.
4. Two touching regions are merged when their boundary is not a constriction:
   ``saddle(D) ≥ merge_ratio · max(max D_a, max D_b)`` — rooms separated by a doorway (a narrow
   passage) stay apart, a room split by a sofa-induced local maximum is rejoined.
5. Tiny regions (< ``min_area_m2``) are absorbed into the neighbour they share most border with.

The result :class:`AreaMap` gives the label of every cell (0 = not walkable), each area's size and
centroid, and the *portals* (connected boundary segments) between adjacent areas.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

NOT_WALKABLE = 0


@dataclass
class Portal:
    """A connected piece of boundary between areas ``a`` and ``b`` (e.g. a doorway)."""

    a: int
    b: int
    cells: np.ndarray  # (N, 2) [row, col] cells on the a side
    centre_rc: tuple[float, float]
    width_m: float
    clearance_m: float  # max distance-to-wall along the portal (half the passage width)


@dataclass
class AreaMap:
    labels: np.ndarray  # (rows, cols) int32; 0 = not walkable, 1..n areas
    cell_m: float
    clearance: np.ndarray  # (rows, cols) float32 distance to the nearest wall (m)
    portals: list[Portal] = field(default_factory=list)

    @property
    def n_areas(self) -> int:
        return int(self.labels.max())

    def area_of_cell(self, row: int, col: int) -> int:
        r = int(np.clip(row, 0, self.labels.shape[0] - 1))
        c = int(np.clip(col, 0, self.labels.shape[1] - 1))
        return int(self.labels[r, c])

    def sizes_m2(self) -> dict[int, float]:
        counts = np.bincount(self.labels.ravel(), minlength=self.n_areas + 1)
        return {i: float(counts[i] * self.cell_m**2) for i in range(1, self.n_areas + 1)}

    def centroids_rc(self) -> dict[int, tuple[float, float]]:
        idx = list(range(1, self.n_areas + 1))
        cs = ndimage.center_of_mass(np.ones_like(self.labels), self.labels, idx)
        return {i: (float(r), float(c)) for i, (r, c) in zip(idx, cs)}

    def neighbours(self, area: int) -> set[int]:
        out = set()
        for p in self.portals:
            if p.a == area:
                out.add(p.b)
            elif p.b == area:
                out.add(p.a)
        return out

    def portals_of(self, area: int) -> list[Portal]:
        return [p for p in self.portals if p.a == area or p.b == area]


def segment_areas(mask: np.ndarray, cell_m: float, *, min_seed_clearance_m: float = 0.35,
                  merge_ratio: float = 0.6, min_area_m2: float = 1.5,
                  smooth_m: float = 0.1) -> AreaMap:
    """Segment a walkability mask into areas (see the module docstring)."""
    mask = np.asarray(mask, dtype=bool)
    if mask.ndim != 2:
        raise ValueError("mask must be 2-D (rows, cols)")
    clearance = ndimage.distance_transform_edt(mask).astype(np.float32) * float(cell_m)
    if not mask.any():
        return AreaMap(np.zeros(mask.shape, np.int32), cell_m, clearance)
    d = ndimage.gaussian_filter(clearance, sigma=max(smooth_m / cell_m, 0.0)) if smooth_m > 0 else clearance
    d = np.where(mask, d, 0.0)
    # seeds: plateau-merged local maxima of clearance
    win = max(3, int(round(0.6 / cell_m)) | 1)
    peaks = (d >= ndimage.maximum_filter(d, size=win) - 1e-6) & (d >= min_seed_clearance_m) & mask
    markers, n_seeds = ndimage.label(peaks, structure=np.ones((3, 3)))
    # every connected component of the mask needs at least one seed (narrow corridors)
    comps, n_comps = ndimage.label(mask, structure=np.ones((3, 3)))
    seeded = set(np.unique(comps[markers > 0]).tolist()) - {0}
    for comp in range(1, n_comps + 1):
        if comp not in seeded:
            cells = np.argwhere(comps == comp)
            best = cells[np.argmax(d[cells[:, 0], cells[:, 1]])]
            n_seeds += 1
            markers[best[0], best[1]] = n_seeds
    labels = _watershed(d, markers, mask)
    labels = _merge_non_constrictions(labels, d, merge_ratio)
    labels = _absorb_small(labels, min_area_m2 / cell_m**2)
    labels = _relabel(labels)
    portals = find_portals(labels, clearance, cell_m)
    return AreaMap(labels.astype(np.int32), float(cell_m), clearance, portals)


def _watershed(d: np.ndarray, markers: np.ndarray, mask: np.ndarray) -> np.ndarray:
    from skimage.segmentation import watershed

    return watershed(-d, markers=markers, mask=mask, connectivity=1).astype(np.int32)


def _boundary_pairs(labels: np.ndarray):
    """Yield (a, b, values-index) for horizontally and vertically adjacent cells of different areas."""
    for axis in (0, 1):
        a = labels.take(range(labels.shape[axis] - 1), axis=axis)
        b = labels.take(range(1, labels.shape[axis]), axis=axis)
        sel = (a != b) & (a > 0) & (b > 0)
        yield axis, a, b, sel


def _saddles(labels: np.ndarray, d: np.ndarray) -> dict[tuple[int, int], float]:
    out: dict[tuple[int, int], float] = {}
    for axis, a, b, sel in _boundary_pairs(labels):
        da = d.take(range(d.shape[axis] - 1), axis=axis)
        db = d.take(range(1, d.shape[axis]), axis=axis)
        vals = np.minimum(da, db)[sel]
        for x, y, v in zip(a[sel], b[sel], vals):
            key = (int(min(x, y)), int(max(x, y)))
            if v > out.get(key, -1.0):
                out[key] = float(v)
    return out


def _merge_non_constrictions(labels: np.ndarray, d: np.ndarray, ratio: float) -> np.ndarray:
    labels = labels.copy()
    while True:
        peak = ndimage.maximum(d, labels, index=np.arange(labels.max() + 1))
        saddles = _saddles(labels, d)
        best = None
        for (a, b), s in saddles.items():
            score = s / max(max(peak[a], peak[b]), 1e-6)
            if score >= ratio and (best is None or score > best[0]):
                best = (score, a, b)
        if best is None:
            return labels
        _, a, b = best
        labels[labels == b] = a


def _absorb_small(labels: np.ndarray, min_cells: float) -> np.ndarray:
    labels = labels.copy()
    changed = True
    while changed:
        changed = False
        counts = np.bincount(labels.ravel())
        for lab in np.argsort(counts):
            if lab == 0 or counts[lab] == 0 or counts[lab] >= min_cells:
                continue
            region = labels == lab
            ring = ndimage.binary_dilation(region, structure=np.ones((3, 3))) & ~region
            neigh = labels[ring]
            neigh = neigh[(neigh > 0) & (neigh != lab)]
            if neigh.size == 0:
                continue  # an isolated small island stays its own area
            labels[region] = np.bincount(neigh).argmax()
            changed = True
            break
    return labels


def _relabel(labels: np.ndarray) -> np.ndarray:
    uniq = np.unique(labels)
    uniq = uniq[uniq > 0]
    lut = np.zeros(int(labels.max()) + 1, np.int32)
    lut[uniq] = np.arange(1, len(uniq) + 1)
    return lut[labels]


def find_portals(labels: np.ndarray, clearance: np.ndarray, cell_m: float) -> list[Portal]:
    """Connected boundary segments between every pair of adjacent areas."""
    portals: list[Portal] = []
    pairs: dict[tuple[int, int], np.ndarray] = {}
    for _axis, a, b, sel in _boundary_pairs(labels):
        rows, cols = np.nonzero(sel)
        for r, c in zip(rows, cols):
            x, y = int(a[r, c]), int(b[r, c])
            key = (min(x, y), max(x, y))
            pairs.setdefault(key, np.zeros(labels.shape, bool))
            pairs[key][r, c] = True  # the cell on the lower-index side of the boundary
    for (x, y), cells_mask in sorted(pairs.items()):
        grown = ndimage.binary_dilation(cells_mask, structure=np.ones((3, 3)))
        comp, n = ndimage.label(grown, structure=np.ones((3, 3)))
        for k in range(1, n + 1):
            cells = np.argwhere((comp == k) & cells_mask)
            if cells.size == 0:
                continue
            extent = np.ptp(cells, axis=0).max() + 1
            portals.append(Portal(x, y, cells, tuple(cells.mean(axis=0).tolist()), float(extent * cell_m),
                                  float(clearance[cells[:, 0], cells[:, 1]].max())))
    return portals


def agreement_with_rooms(labels: np.ndarray, room_labels: np.ndarray) -> dict[str, float]:
    """Compare a segmentation with true rooms (both int grids, 0 = ignore).

    ``purity``: fraction of cells whose area's majority room is their room; ``coverage``: fraction
    of cells whose room's majority area is their area; ``ari``: adjusted Rand index over cells.
    """
    sel = (labels > 0) & (room_labels > 0)
    a = labels[sel].astype(np.int64)
    r = room_labels[sel].astype(np.int64)
    if a.size == 0:
        return {"purity": 0.0, "coverage": 0.0, "ari": 0.0, "areas": 0, "rooms": 0}
    _, ai = np.unique(a, return_inverse=True)
    _, ri = np.unique(r, return_inverse=True)
    table = np.zeros((ai.max() + 1, ri.max() + 1), np.int64)
    np.add.at(table, (ai, ri), 1)
    purity = table.max(axis=1).sum() / a.size
    coverage = table.max(axis=0).sum() / a.size

    def comb2(x):
        x = np.asarray(x, dtype=np.float64)
        return (x * (x - 1) / 2).sum()

    sum_ij = comb2(table)
    sum_a = comb2(table.sum(axis=1))
    sum_b = comb2(table.sum(axis=0))
    total = comb2([a.size])
    expected = sum_a * sum_b / total if total else 0.0
    max_idx = (sum_a + sum_b) / 2
    ari = (sum_ij - expected) / (max_idx - expected) if max_idx != expected else 1.0
    return {"purity": float(purity), "coverage": float(coverage), "ari": float(ari),
            "areas": int(table.shape[0]), "rooms": int(table.shape[1])}
