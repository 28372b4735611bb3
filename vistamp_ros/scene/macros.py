"""Generator blocks of the scene format, expanded into plain axis-aligned boxes.

* ``walls``: a box with rectangular through-holes (doors, windows), cut into as few boxes as a row sweep gives:
  a windowed wall becomes sill + lintel + pillars, a wall with a door becomes two jambs + a lintel.
* ``open_boxes``: a thin-walled box with some faces missing (an open-top container, an open-front shelf).

Both functions take already-validated numbers and raise ``ValueError`` with the problem only; the loader adds
the file and entry to the message.
"""

from __future__ import annotations

import numpy as np

FACES = ("-x", "+x", "-y", "+y", "-z", "+z")


def _clean(v: np.ndarray) -> np.ndarray:
    """Round away float noise from sums like 1.13 - 0.02, so expanded boxes meet exactly."""
    return np.round(v, 12)


def wall_long_axis(lo: np.ndarray, hi: np.ndarray) -> int:
    """0 (x) or 1 (y): the horizontal axis along which the wall runs (the longer horizontal extent)."""
    ext = hi - lo
    return 0 if ext[0] >= ext[1] else 1


def _subtract(lo: float, hi: float, cuts: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """[lo, hi] minus the union of the intervals in ``cuts``, as a sorted list of non-empty intervals."""
    out, cur = [], lo
    for a, b in sorted(cuts):
        if a > cur:
            out.append((cur, min(a, hi)))
        cur = max(cur, b)
    if cur < hi:
        out.append((cur, hi))
    return [(a, b) for a, b in out if b - a > 1e-12]


def expand_wall(lo: np.ndarray, hi: np.ndarray, holes: list[tuple[tuple[float, float], tuple[float, float]]]):
    """Boxes ``[(lo, hi), ...]`` filling the wall box minus its holes.

    ``holes[k] = ((a, b), (z0, z1))``: the hole spans ``[a, b]`` along the wall's long axis (world coordinate) and
    ``[z0, z1]`` in height, and goes through the full thickness. Holes must lie inside the wall and not overlap.
    """
    u = wall_long_axis(lo, hi)
    for k, ((a, b), (z0, z1)) in enumerate(holes):
        if not a < b or not z0 < z1:
            raise ValueError(f"holes[{k}]: span and z must be increasing, got span [{a}, {b}], z [{z0}, {z1}]")
        if a < lo[u] or b > hi[u] or z0 < lo[2] or z1 > hi[2]:
            axis = "xy"[u]
            raise ValueError(
                f"holes[{k}]: span [{a}, {b}] x z [{z0}, {z1}] is not inside the wall "
                f"({axis} [{lo[u]}, {hi[u]}], z [{lo[2]}, {hi[2]}])"
            )
        for j in range(k):
            (c, d), (w0, w1) = holes[j]
            if min(b, d) > max(a, c) and min(z1, w1) > max(z0, w0):
                raise ValueError(f"holes[{k}] overlaps holes[{j}]")
    zs = sorted({float(lo[2]), float(hi[2]), *(z for _, zz in holes for z in zz)})
    rows: list[list] = []  # [z_lo, z_hi, segments]
    for za, zb in zip(zs[:-1], zs[1:]):
        cuts = [span for span, (z0, z1) in holes if z0 <= za and z1 >= zb]
        segs = _subtract(float(lo[u]), float(hi[u]), cuts)
        if rows and rows[-1][2] == segs:
            rows[-1][1] = zb
        else:
            rows.append([za, zb, segs])
    boxes = []
    for za, zb, segs in rows:
        for a, b in segs:
            blo, bhi = lo.copy(), hi.copy()
            blo[u], bhi[u], blo[2], bhi[2] = a, b, za, zb
            boxes.append((_clean(blo), _clean(bhi)))
    return boxes


def expand_open_box(lo: np.ndarray, hi: np.ndarray, thickness: float, open_faces: list[str]):
    """``[(face, lo, hi), ...]``: one plate per closed face of the box ``[lo, hi]``, plates ``thickness`` thick.

    Plates do not overlap: z plates span the full footprint, x walls fit between them, y walls between both.
    """
    for f in open_faces:
        if f not in FACES:
            raise ValueError(f"open: unknown face {f!r} (use {', '.join(FACES)})")
    if len(set(open_faces)) != len(open_faces):
        raise ValueError(f"open: repeated face in {open_faces}")
    if not thickness > 0:
        raise ValueError(f"thickness must be positive, got {thickness}")
    closed = [f for f in FACES if f not in open_faces]
    for axis in range(3):
        n = sum(1 for f in closed if f[1] == "xyz"[axis])
        if n and not (hi[axis] - lo[axis]) > n * thickness:
            raise ValueError(
                f"{'xyz'[axis]} extent {hi[axis] - lo[axis]:g} too small for {n} plate(s) {thickness:g} thick"
            )
    inner_lo, inner_hi = lo.copy(), hi.copy()  # shrinks as plates are placed: z first, then x, then y
    plates = []
    for axis in (2, 0, 1):
        for sign in "-+":
            face = sign + "xyz"[axis]
            if face not in closed:
                continue
            plo, phi = inner_lo.copy(), inner_hi.copy()
            if sign == "-":
                phi[axis] = lo[axis] + thickness
            else:
                plo[axis] = hi[axis] - thickness
            plates.append((face, _clean(plo), _clean(phi)))
        if f"-{'xyz'[axis]}" in closed:
            inner_lo[axis] = lo[axis] + thickness
        if f"+{'xyz'[axis]}" in closed:
            inner_hi[axis] = hi[axis] - thickness
    return plates
