"""Geometry of the facet pieces the exploration of :mod:`._explore` still has to cover, in the
coordinates ``y`` of a facet's plane: what is left of a piece once a region is taken away
(:func:`subtract`), where a region beyond leaves its widest gap (:func:`widest_gap`), and the
points to aim at. Kept apart from the exploration because it is polytope arithmetic on one
piece, with no queue and no solver."""

from __future__ import annotations

import numpy as np

from oculomotor.control.mpqp._reduce import Reduced
from oculomotor.control.mpqp._regions import CUT, MAX_DEPTH, R_PIECE, TOUCH, CReg, Facet, Piece
from oculomotor.control.polytope import (
    Counter,
    ccw,
    chebyshev,
    clip,
    restrict,
    rows_cutting,
    vertices,
)


def subtract(
    piece: Piece,
    f: Facet,
    reg: CReg,
    counter: Counter,
    events: dict[str, int],
    y: np.ndarray | None = None,
) -> list[Piece] | None:
    """What is left of ``piece`` (of facet ``f``) once region ``reg`` is taken away (None: no
    progress); ``y``: a point of the piece near which the region was found."""
    G2, g2, ok = restrict(reg.A, reg.b, f.origin, f.Q, tol=TOUCH, unit=False)
    if not ok:
        return None
    cut = rows_cutting(piece.G, piece.g, piece.centre, G2, g2, counter, CUT, piece.V)
    if cut.size == 0:
        return []
    nrm = np.linalg.norm(G2[cut], axis=1)
    G2, g2 = G2[cut] / nrm[:, None], g2[cut] / nrm
    need = min(R_PIECE, 0.25 * piece.radius)
    # the ball at y in the overlap, if wide enough, settles it without the LP
    rho = -np.inf
    if y is not None:
        rho = min(float(np.min(piece.g - piece.G @ y)), float(np.min(g2 - G2 @ y)))
    if rho < need:
        _, rho = chebyshev(np.vstack([piece.G, G2]), np.concatenate([piece.g, g2]), counter)
    # progress when the region covers a ball of the piece: R_PIECE wide, or a quarter of
    # the piece's own ball for pieces barely wider than R_PIECE (which could not
    # otherwise be split; their parts narrower than R_PIECE are dropped). Splits are
    # limited in depth: a piece still left after MAX_DEPTH of them is unresolved.
    if rho < need or piece.depth >= MAX_DEPTH:
        return None
    events["non_facet_to_facet"] += 1
    return _split(piece, G2, g2, counter)


def _split(piece: Piece, G2: np.ndarray, g2: np.ndarray, counter: Counter) -> list[Piece]:
    """The set difference of ``piece`` and ``{G2 y <= g2}`` (unit rows that cut it) as
    disjoint sub-pieces, one beyond each row and within the rows before it; parts narrower
    than ``R_PIECE`` are dropped. In a plane the parts are clipped polygons: their vertices
    give centres and radii (an LP only when that radius is too small to tell), as for the
    facets."""
    poly = None
    if piece.G.shape[1] == 2:
        V = piece.V if piece.V is not None else vertices(piece.G, piece.g, piece.centre)
        poly = None if V is None or V.shape[0] < 3 else ccw(V)
    out = []
    G, g = piece.G, piece.g
    for k in range(G2.shape[0]):
        Gk = np.vstack([G, -G2[k]])
        gk = np.concatenate([g, [-g2[k]]])
        yk, rk, Vk = None, -np.inf, None
        if poly is not None:
            Vk = clip(poly, -G2[k], -g2[k])
            if Vk.shape[0] >= 3:
                yk = Vk.mean(axis=0)
                rk = float(np.min(gk - Gk @ yk))
            poly = clip(poly, G2[k], g2[k])
        if yk is None or rk < R_PIECE:
            yk, rk = chebyshev(Gk, gk, counter)
        if yk is not None and rk >= R_PIECE:
            Vk = Vk if Vk is not None and Vk.shape[0] >= 3 else None
            out.append(
                Piece(piece.region, piece.facet, Gk, gk, yk, min(rk, 1.0), piece.depth + 1, Vk)
            )
        G = np.vstack([G, G2[k]])
        g = np.concatenate([g, [g2[k]]])
    return out


def widest_gap(piece: Piece, f: Facet, n: np.ndarray, reg: CReg) -> tuple[np.ndarray, float]:
    """Where the region ``reg`` (beyond the facet ``f``, normal ``n``) leaves the widest gap
    over the piece: a point ``y`` of the piece and the gap's thickness along ``n`` there."""
    V = piece.V if piece.V is not None else vertices(piece.G, piece.g, piece.centre)
    pts = [piece.centre] if V is None else [piece.centre, *list(V)]
    dots = reg.A @ n

    def thickness(y: np.ndarray) -> float:
        gap = reg.A @ (f.origin + f.Q @ y) - reg.b
        bad = gap > 0.0
        if np.any(bad & (dots >= -1e-12)):
            return np.inf
        return float(np.max(gap[bad] / -dots[bad], initial=0.0))

    aims = [piece.centre] + [v + frac * (piece.centre - v) for v in pts[1:] for frac in (0.05, 0.3)]
    th = np.array([thickness(y) for y in aims])
    k = int(np.argmax(th))
    return aims[k], float(th[k])


def probes(piece: Piece) -> list[np.ndarray]:
    """Points of ``piece``: its centre, and points 5% and 30% of the way from each vertex
    towards it (when its vertices are known or found)."""
    V = piece.V if piece.V is not None else vertices(piece.G, piece.g, piece.centre)
    return [piece.centre] + (
        [] if V is None else [v + t * (piece.centre - v) for v in V for t in (0.05, 0.3)]
    )


def jitter(piece: Piece, lat: float, rng: np.random.Generator) -> np.ndarray:
    """The piece's centre moved a random ``lat`` share of its radius or less, in a random
    direction (none when ``lat`` is 0)."""
    y = piece.centre
    if lat > 0.0 and y.size:
        u = rng.normal(size=y.size)
        y = y + lat * piece.radius * rng.uniform() * u / np.linalg.norm(u)
    return y


def leaves_domain(red: Reduced, xc: np.ndarray, n: np.ndarray) -> bool:
    """Whether ``xc`` lies on a face of the domain that the direction ``n`` leaves by."""
    return bool(np.any((red.P @ n > 1e-9) & (red.P @ xc >= red.q - 1e-9)))
