"""Critical regions of the reduced mp-QP built from their affine laws, in the unit-box
parameter ``theta``: the records the exploration (:mod:`._explore`) works with, the tolerances
it shares, and the construction of a region and its facets from an active set's law. Kept
apart from the exploration because this is pure geometry: a law in, a polytope out, no queue
and no memory of other regions."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from oculomotor.control.mpqp._reduce import Law, Reduced
from oculomotor.control.polytope import (
    Counter,
    chebyshev,
    hull,
    irredundant,
    normalise,
    null_basis,
    restrict,
    vertices,
)

# Tolerances, in units of the unit-box parameter (a box side is 2).
R_REGION = 1e-8  # regions whose inscribed ball is smaller are treated as lower dimensional
R_PIECE = 1e-7  # facet pieces smaller than this (in the facet plane) are not explored
TOUCH = 1e-7  # a region touches a facet plane when it reaches it to within this
CUT = 1e-7  # a region row cuts a facet piece when it is violated there by more than this
GAP = 1e-7  # a gap thinner than this between a facet and the region beyond is tolerated
MAX_DEPTH = 64  # a piece split this many times without being resolved is left unresolved
HOLD = 1e-7  # a region "holds" a point it excludes by at most this (when none holds it exactly)


@dataclass
class Facet:
    """Facet ``row`` of a region: plane ``theta = origin + Q y``; ``{G y <= g}`` is the facet."""

    row: int
    origin: np.ndarray
    Q: np.ndarray
    G: np.ndarray
    g: np.ndarray
    centre: np.ndarray
    radius: float
    V: np.ndarray | None = None  # (k, n-1) its vertices in y, when known


@dataclass
class CReg:
    """A critical region in theta: ``{A theta <= b}`` (unit rows, irredundant), its law."""

    A: np.ndarray
    b: np.ndarray
    on_domain: np.ndarray  # (m,) bool: row is a domain row (not explored across)
    law: Law
    centre: np.ndarray
    radius: float
    source: np.ndarray  # (m,) reduced row of each row (m + j: multiplier of K[j]; -1: domain)
    lo: np.ndarray  # (d,), (d,): a box holding the region
    hi: np.ndarray
    facets: list[Facet] = field(default_factory=list)
    V: np.ndarray | None = None  # (k, d) its vertices (Qhull's, checked), when known


@dataclass
class Piece:
    """Part ``{G y <= g}`` of facet ``facet`` of region ``region`` not yet known covered."""

    region: int
    facet: int
    G: np.ndarray
    g: np.ndarray
    centre: np.ndarray
    radius: float
    depth: int = 0
    V: np.ndarray | None = None  # (k, n-1) its vertices, when known


Rows = tuple[np.ndarray, np.ndarray, np.ndarray]


def region_rows(
    red: Reduced, law: Law, hash_: np.ndarray, theta: np.ndarray | None = None
) -> Rows | str | None:
    """The candidate rows of the region of ``law``: unit rows, constant rows, rows implied
    by the unit box and duplicates dropped; ``(A, b, origin)`` (origin -1: domain row), or
    None when the region is empty, or "excludes" when it excludes ``theta`` (if given) by
    more than ``HOLD``. ``hash_`` (d,): the fixed random projection that groups duplicates."""
    coef, rhs, origin, ok = red.region_rows(law)
    if not ok:
        return None
    A, b, kept, ok = normalise(coef, rhs, zero_tol=0.0)
    if not ok:
        return None
    if theta is not None and A.shape[0] and float(np.max(A @ theta - b)) > HOLD:
        return "excludes"
    origin = origin[kept]
    # rows implied by the unit box
    box_red = (np.abs(A).sum(axis=1) <= b - 1e-12) & (origin >= 0)
    A, b, origin = A[~box_red], b[~box_red], origin[~box_red]
    if A.shape[0] == 0:
        return A, b, origin
    return _without_duplicates(A, b, origin, hash_)


def _without_duplicates(
    A: np.ndarray, b: np.ndarray, origin: np.ndarray, hash_: np.ndarray
) -> Rows:
    """Rows ``A x <= b`` with duplicates dropped: the tightest of each group is kept, and it is
    a domain row (origin -1) if a domain row ties with it. Rows are grouped by a random
    projection of their rounded coefficients, checked (a collision: grouped exactly)."""
    R = np.round(A, 9)
    _, inv = np.unique(R @ hash_[: A.shape[1]], return_inverse=True)
    inv = inv.ravel()
    sel = _tightest_of_groups(inv, b)
    if not np.array_equal(R, R[sel][inv]):  # a collision: group exactly
        _, inv = np.unique(R, axis=0, return_inverse=True)
        inv = inv.ravel()
        sel = _tightest_of_groups(inv, b)
    ties = (origin < 0) & (b <= b[sel][inv] + 1e-9)
    dom = np.bincount(inv[ties], minlength=sel.size) > 0
    idx = np.argsort(sel)
    sel = sel[idx]
    return A[sel], b[sel], np.where(dom[idx], -1, origin[sel])


def _tightest_of_groups(inv: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The row of least ``b`` in each group of ``inv`` (group labels), groups in order."""
    order = np.lexsort((b, inv))  # by group, tightest first
    first = np.ones(order.size, dtype=bool)
    first[1:] = inv[order[1:]] != inv[order[:-1]]
    return order[first]


def build_region(
    law: Law, rows: Rows, hint: np.ndarray | None, counter: Counter, events: dict[str, int]
) -> CReg | None:
    """The region of ``law`` from its candidate ``rows`` (None if lower dimensional, counted
    in ``events``); ``hint``: a point in or near it. Redundant rows are dropped (by Qhull, which
    also gives the vertices, else by LPs), then its facets are laid out for the exploration."""
    A, b, origin = rows
    centre, radius = chebyshev(A, b, counter, hint=hint)
    if centre is None or radius < R_REGION:
        events["lower_dimensional"] += 1
        return None
    d = A.shape[1]
    hv = hull(A, b, centre) if d >= 2 else None
    if hv is None:
        keep = irredundant(A, b, centre, counter)
        V = None
    else:
        keep, V = hv
    A, b, origin = A[keep], b[keep], origin[keep]
    lo, hi = _bounding_box(A, b, centre, V)
    reg = CReg(A, b, origin < 0, law, centre, radius, origin, lo, hi, V=V)
    slack = None if V is None else b[:, None] - A @ V.T  # (m, k)
    for i in range(A.shape[0]):
        if reg.on_domain[i]:
            continue
        facet = facet_of(A, b, i, V, slack, counter)
        if facet is not None:
            reg.facets.append(facet)
    return reg


def _bounding_box(
    A: np.ndarray, b: np.ndarray, centre: np.ndarray, V: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """A box ``(lo, hi)`` holding ``{A x <= b}``: from its checked vertices ``V``, else from
    unchecked ones generously widened, else (no vertices) the whole space."""
    d = A.shape[1]
    if V is None:
        Vb = vertices(A, b, centre)
        pad = 1e-6
    else:
        Vb, pad = V, 1e-7
    if Vb is None or Vb.shape[0] == 0:
        return np.full(d, -np.inf), np.full(d, np.inf)
    return Vb.min(axis=0) - pad, Vb.max(axis=0) + pad


def facet_of(
    A: np.ndarray,
    b: np.ndarray,
    i: int,
    V: np.ndarray | None,
    slack: np.ndarray | None,
    counter: Counter,
) -> Facet | None:
    """Facet ``i`` of the region ``A x <= b`` (vertices ``V`` with their ``slack``
    ``(m, k)``, if known) in its own coordinates, or None if it is too thin to cross."""
    d = A.shape[1]
    others = np.arange(A.shape[0]) != i
    Q = null_basis(A[i])
    o = b[i] * A[i]
    G, g, ok = restrict(A[others], b[others], o, Q)
    if not ok:
        return None
    # centre and radius from the facet's vertices (their mean is in its relative
    # interior; the ball there is a lower bound of the Chebyshev ball); an LP when
    # that ball is too small to tell
    Vy = None
    yc, rho = None, -np.inf
    if V is not None and slack is not None:
        Vi = V[slack[i] <= 1e-9]
        if Vi.shape[0] >= d:
            Vy = (Vi - o) @ Q
            yc = Vy.mean(axis=0)
            rho = float(np.min(g - G @ yc, initial=1.0))
    if yc is None or rho < R_PIECE:
        yc, rho = chebyshev(G, g, counter)
        Vy = None
    if yc is None or rho < R_PIECE:
        return None
    return Facet(i, o, Q, G, g, yc, min(rho, 1.0), Vy)
