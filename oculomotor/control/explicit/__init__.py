"""Explicit laws: compiled from the mp-QP solver, cached on disk, evaluated in compiled code.

:func:`compile_lp` solves a problem's LP over its feasible box once (:class:`CompiledLP`, kept
in the :class:`~oculomotor.control.cache.DiskCache`); :class:`ExplicitLaw` and
:class:`ExplicitMinTimeSaccadeLaw` answer ``law(p) -> (u, info)`` from the regions, through a
point-location tree (:class:`HyperplaneTree`) searched by numba kernels (:class:`LawTable`).

May import: numpy, scipy, numba, wurlitzer, :mod:`oculomotor.control.problems`,
:mod:`oculomotor.control.mpqp` and the control-level modules :mod:`~oculomotor.control.law`,
:mod:`~oculomotor.control.cache` and :mod:`~oculomotor.control.polytope`. Nothing from the
planner.
"""

from oculomotor.control.explicit._compiled import (
    DEFAULT_EPS,
    SOLVER_VERSION,
    CompiledLP,
    compile_lp,
    feasible_box,
)
from oculomotor.control.explicit._explicit import (
    ExplicitLaw,
    ExplicitMinTimeSaccadeLaw,
)
from oculomotor.control.explicit._fastloc import (
    HULL_MARGIN,
    LANDED,
    NONE,
    LawPart,
    LawTable,
    TreeArrays,
    evaluate_flat,
    locate_kernel,
)
from oculomotor.control.explicit._native_output import (
    native_stdout_to_stderr,
)
from oculomotor.control.explicit._pointloc import (
    TREE_VERSION,
    HyperplaneTree,
    hull_rows,
)

__all__ = [
    "DEFAULT_EPS",
    "HULL_MARGIN",
    "LANDED",
    "NONE",
    "SOLVER_VERSION",
    "TREE_VERSION",
    "CompiledLP",
    "ExplicitLaw",
    "ExplicitMinTimeSaccadeLaw",
    "HyperplaneTree",
    "LawPart",
    "LawTable",
    "TreeArrays",
    "compile_lp",
    "evaluate_flat",
    "feasible_box",
    "hull_rows",
    "locate_kernel",
    "native_stdout_to_stderr",
]
