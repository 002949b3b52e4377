"""The multi-parametric QP solver: the explicit, piecewise-affine optimiser of a problem.

:func:`solve_mpqp` partitions a box of parameters into critical regions, each with its affine
law (the method is in the docstring of :mod:`oculomotor.control.mpqp._solver`);
:func:`from_lp_matrices` states an (epsilon-regularised) LP of the problems layer as a
:class:`StandardQP`. The exploration (``_explore``, with its parts: region construction
``_regions``, active sets ``_activesets``, facet pieces ``_pieces``, point location ``_locate``)
and the reduced, scaled problem it works on (``_reduce``) are private.

May import: numpy, scipy, highspy, :mod:`oculomotor.control.problems` (the LP matrices, the
pointwise QP) and :mod:`oculomotor.control.polytope`. Nothing from the explicit or planner
layers.
"""

from oculomotor.control.mpqp._solver import (
    ExplicitSolution,
    Region,
    StandardQP,
    from_lp_matrices,
    solve_mpqp,
)

__all__ = [
    "ExplicitSolution",
    "Region",
    "StandardQP",
    "from_lp_matrices",
    "solve_mpqp",
]
