"""Marching-cubes case tables, built at import from one rule instead of typed in.

A cube's corner ``c`` sits at (c & 1, c >> 1 & 1, c >> 2 & 1); corner ``c`` is
inside when bit ``c`` of the case number is set (field < 0).  On each face the
crossings are joined so that every inside corner of an ambiguous face (inside
corners on a diagonal) is cut off on its own.  The rule reads only the face's
four corners, so two cells that share a face draw the same segments on it, which
is what makes the surface closed and manifold across cells.  The segments of a
cell chain into loops, each triangulated as a fan, oriented so that triangles
face the outside (counter-clockwise seen from where the field is positive).
"""

from __future__ import annotations

from functools import cache

import numpy as np

CORNERS = np.array([(c & 1, c >> 1 & 1, c >> 2 & 1) for c in range(8)], dtype=np.int64)

# Edge e = 4 * axis + j: from corner EDGE_CORNERS[e, 0] one step along ``axis``.
EDGE_CORNERS = np.array([(c, c | 1 << a) for a in range(3) for c in range(8)
                         if not c >> a & 1], dtype=np.int64)
EDGE_AXIS = np.repeat(np.arange(3), 4)


def _edge(a: int, b: int) -> int:
    lo, hi = min(a, b), max(a, b)
    return int(np.flatnonzero((EDGE_CORNERS[:, 0] == lo) & (EDGE_CORNERS[:, 1] == hi))[0])


def _faces() -> list[tuple[list[int], np.ndarray]]:
    """The six faces: corners in cyclic order and the outward normal."""
    faces = []
    for a in range(3):
        b, c = [x for x in range(3) if x != a]
        for s in (0, 1):
            ring = [s << a | u << b | v << c for u, v in ((0, 0), (1, 0), (1, 1), (0, 1))]
            normal = np.zeros(3)
            normal[a] = 2 * s - 1
            faces.append((ring, normal))
    return faces


def _midpoint(e: int) -> np.ndarray:
    return CORNERS[EDGE_CORNERS[e]].mean(axis=0)


def _segments(case: int) -> list[tuple[int, int, frozenset[int]]]:
    """Directed segments (from edge, to edge, faces they lie on) of one case."""
    inside = [bool(case >> c & 1) for c in range(8)]
    segs = []
    for f, (ring, normal) in enumerate(_faces()):
        edges = [_edge(ring[i], ring[(i + 1) % 4]) for i in range(4)]
        cut = [i for i in range(4) if inside[ring[i]] != inside[ring[(i + 1) % 4]]]
        pairs = []
        if len(cut) == 2:
            ins = [CORNERS[ring[i]] for i in range(4) if inside[ring[i]]]
            outs = [CORNERS[ring[i]] for i in range(4) if not inside[ring[i]]]
            pairs.append((edges[cut[0]], edges[cut[1]],
                          np.mean(outs, axis=0) - np.mean(ins, axis=0)))
        elif len(cut) == 4:
            for i in range(4):
                if inside[ring[i]]:
                    e0, e1 = edges[(i - 1) % 4], edges[i]
                    m = (_midpoint(e0) + _midpoint(e1)) / 2
                    pairs.append((e0, e1, m - CORNERS[ring[i]]))
        for e0, e1, outward in pairs:
            # The surface's outward normal N points from inside to outside across
            # the face; its boundary then runs along N x (face normal).
            d = np.cross(outward, normal)
            if np.dot(_midpoint(e1) - _midpoint(e0), d) < 0:
                e0, e1 = e1, e0
            segs.append((e0, e1, frozenset({f})))
    return segs


def _edge_faces(e: int) -> set[int]:
    return {f for f, (ring, _) in enumerate(_faces())
            if set(EDGE_CORNERS[e].tolist()) <= set(ring)}


def _fan(loop: list[int]) -> list[tuple[int, int, int]]:
    """Fan triangles of a loop from an apex whose chords lie on no cube face (a chord
    on a face could be drawn again by the neighbouring cell: an edge of 4 triangles)."""
    k = len(loop)
    for start in range(k):
        ring = loop[start:] + loop[:start]
        chords = ring[2:-1]
        if all(not (_edge_faces(ring[0]) & _edge_faces(v)) for v in chords):
            return [(ring[0], ring[i], ring[i + 1]) for i in range(1, k - 1)]
    raise AssertionError(f"no safe fan apex for loop {loop}")  # checked at import


def _triangles(case: int) -> list[tuple[int, int, int]]:
    nxt = {}
    for e0, e1, _ in _segments(case):
        assert e0 not in nxt, (case, e0)
        nxt[e0] = e1
    tris, seen = [], set()
    for first in sorted(nxt):
        if first in seen:
            continue
        loop, e = [], first
        while e not in seen:
            seen.add(e)
            loop.append(e)
            e = nxt[e]
        assert e == first, (case, loop)
        tris += _fan(loop)
    return tris


def _build() -> tuple[np.ndarray, np.ndarray]:
    cases = [_triangles(c) for c in range(256)]
    width = max(len(t) for t in cases)
    table = np.full((256, width, 3), -1, dtype=np.int64)
    for c, tris in enumerate(cases):
        if tris:
            table[c, :len(tris)] = tris
    return table, np.array([len(t) for t in cases], dtype=np.int64)


# TRIANGLES[case, t] = three local edges (-1 past COUNT[case]).
@cache
def cases() -> tuple[np.ndarray, np.ndarray]:
    """(TRIANGLES, COUNT), built on first use: building them takes a tenth of
    a second, which ``import sdfc`` need not pay."""
    return _build()


def __getattr__(name: str) -> np.ndarray:
    if name in ("TRIANGLES", "COUNT"):
        return cases()[0 if name == "TRIANGLES" else 1]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
