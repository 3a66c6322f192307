"""
The boundary of a set of grid cells as polygons: exact on the grid, with holes.

The area is the union of the cells' squares (side ``step``, centred on the grid points):
a cell is inside exactly when it is marked, so a polygon contains the centre of every
marked cell and of no other.  Each side between a marked and an unmarked cell is an edge
directed with the marked cell on its left; edges are linked into rings, at a corner shared
by two diagonal cells turning left first, so that such cells stay in separate rings that
touch at a point.  Every ring then bounds one 4-connected group of cells: its outer ring
runs counterclockwise and its holes clockwise, the right-hand rule of RFC 7946.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

#: Directions of the edges, counterclockwise: east, north, west, south.
_STEPS = ((1, 0), (0, 1), (-1, 0), (0, -1))


def _edges(mask: np.ndarray) -> list[tuple[tuple[int, int], int, int]]:
    """Return the boundary edges: (start corner (i, j), direction, cell's flat index)."""
    ny, nx = mask.shape
    padded = np.pad(mask, 1)
    inside = padded[1:-1, 1:-1]
    edges = []
    # Per side: the neighbour's offset, the start corner's offset and the direction.
    for (dj, di), (cj, ci), direction in (((-1, 0), (0, 0), 0), ((0, 1), (0, 1), 1),
                                          ((1, 0), (1, 1), 2), ((0, -1), (1, 0), 3)):
        neighbour = padded[1 + dj:1 + dj + ny, 1 + di:1 + di + nx]
        j, i = np.nonzero(inside & ~neighbour)
        edges += [((int(a) + ci, int(b) + cj), direction, int(b) * nx + int(a))
                  for a, b in zip(i, j)]
    return edges


def _rings(edges: list[tuple[tuple[int, int], int, int]]) -> list[tuple[list, int]]:
    """Link the edges into closed rings of corners; return (corners, a cell of the ring)."""
    outgoing: dict[tuple[int, int], list[int]] = {}
    for k, (start, _, _) in enumerate(edges):
        outgoing.setdefault(start, []).append(k)
    used = [False] * len(edges)
    rings = []
    for first in range(len(edges)):
        if used[first]:
            continue
        corners, k = [], first
        while not used[k]:
            used[k] = True
            (i, j), direction, _ = edges[k]
            corners.append((i, j))
            di, dj = _STEPS[direction]
            end = (i + di, j + dj)
            # Left, straight, right: the first unused edge leaving the end corner.
            choices = {edges[e][1]: e for e in outgoing[end] if not used[e]}
            turn = next((d for d in ((direction + 1) % 4, direction, (direction + 3) % 4)
                         if d in choices), None)
            if turn is None:
                break
            k = choices[turn]
        corners.append(corners[0])
        rings.append((corners, edges[first][2]))
    return rings


def _signed_area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.dot(x[:-1], y[1:]) - np.dot(x[1:], y[:-1]))


def cell_polygons(mask: np.ndarray, xs: np.ndarray, ys: np.ndarray, step: float
                  ) -> list[list[np.ndarray]]:
    """
    Return the polygons of the marked cells of ``mask`` (ny, nx) on the grid ``xs``, ``ys``.

    Each polygon is a list of rings, the outer one first, each an (n, 2) array of x, y
    (closed: the last point is the first).
    """
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        return []
    groups, _ = ndimage.label(mask)       # 4-connected (the default structure)
    flat = groups.ravel()
    x0, y0 = xs[0] - 0.5 * step, ys[0] - 0.5 * step
    outer: dict[int, np.ndarray] = {}
    holes: dict[int, list[np.ndarray]] = {}
    for corners, cell in _rings(_edges(mask)):
        c = np.array(corners, dtype=float)
        ring = np.column_stack((x0 + step * c[:, 0], y0 + step * c[:, 1]))
        group = int(flat[cell])
        if _signed_area(ring) > 0:
            outer[group] = ring
        else:
            holes.setdefault(group, []).append(ring)
    return [[outer[g], *holes.get(g, [])] for g in sorted(outer)]


def polygon_area(polygon: list[np.ndarray]) -> float:
    """Return the area of a polygon (outer ring less its holes)."""
    return sum(_signed_area(ring) for ring in polygon)
