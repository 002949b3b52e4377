"""The controllers, in four layers; each imports only from the layers before it.

- :mod:`oculomotor.control.problems`: the CasADi formulations (pursuit min-max, min-time
  saccades, LP assembly) and their online laws: the only CasADi in the package;
- :mod:`oculomotor.control.mpqp`: the multi-parametric QP solver;
- :mod:`oculomotor.control.explicit`: explicit laws (compilation, cache entries, evaluation);
- :mod:`oculomotor.control.planner`: the minimum-time saccade planner.

At this level: the law contract (:mod:`~oculomotor.control.law`), the tunings
(:mod:`~oculomotor.control.tuning`), the polyhedral helpers every layer shares
(:mod:`~oculomotor.control.polytope`), the disk cache (:mod:`~oculomotor.control.cache`,
also used by the command line without loading any layer) and, above every layer, the one entry
point to a unit's laws (:mod:`~oculomotor.control.laws`).

This module imports nothing, so importing one layer loads only what that layer needs.
"""
