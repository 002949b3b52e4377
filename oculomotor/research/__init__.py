"""Research tools: the metrics a behaviour study needs beyond a run's own result.

:func:`research_metrics` turns one run (its scenario and :class:`~oculomotor.sim.result.SimResult`)
into a flat dict of scalars (one Parquet row per run): time to first detection of the targets,
visual-field coverage per second, binocular overlap, the saccadic main sequence and
inter-saccade intervals. The records behind it (:mod:`oculomotor.research.metrics`) are public
too.
"""

from typing import TYPE_CHECKING

from oculomotor._lazy import attach

if TYPE_CHECKING:
    from oculomotor.research.metrics import (
        DEFAULT_GRID,
        BinocularOverlap,
        Coverage,
        EyeCoverage,
        EyeGeometry,
        IntervalStats,
        MainSequence,
        TargetDetection,
        binocular_overlap,
        detection_times,
        eye_geometry,
        field_of_regard,
        footprint_masks,
        in_footprint,
        key_suffix,
        main_sequence,
        research_metrics,
        saccade_intervals,
        saccade_onsets,
        sphere_grid,
        target_unit_angles,
        visual_coverage,
    )
else:  # type checkers read the imports above; at run time the names come on first use
    __getattr__, __dir__ = attach(
        __name__,
        {
            "oculomotor.research.metrics": (
                "DEFAULT_GRID",
                "BinocularOverlap",
                "Coverage",
                "EyeCoverage",
                "EyeGeometry",
                "IntervalStats",
                "MainSequence",
                "TargetDetection",
                "binocular_overlap",
                "detection_times",
                "eye_geometry",
                "field_of_regard",
                "footprint_masks",
                "in_footprint",
                "key_suffix",
                "main_sequence",
                "research_metrics",
                "saccade_intervals",
                "saccade_onsets",
                "sphere_grid",
                "target_unit_angles",
                "visual_coverage",
            ),
        },
    )

__all__ = [
    "DEFAULT_GRID",
    "BinocularOverlap",
    "Coverage",
    "EyeCoverage",
    "EyeGeometry",
    "IntervalStats",
    "MainSequence",
    "TargetDetection",
    "binocular_overlap",
    "detection_times",
    "eye_geometry",
    "field_of_regard",
    "footprint_masks",
    "in_footprint",
    "key_suffix",
    "main_sequence",
    "research_metrics",
    "saccade_intervals",
    "saccade_onsets",
    "sphere_grid",
    "target_unit_angles",
    "visual_coverage",
]
