"""Formation metrics: pattern score, uniformity, coverage, composite, convergence step, min separation (EVALUATION.md)."""

from groundstation.metrics.formation import (COMPOSITE_WEIGHTS, COVER_RADIUS_FACTOR, FormationMetrics, composite,
                                             convergence_step, cover_radius, coverage, formation_metrics,
                                             min_separation, nearest_neighbour_distance, pattern_score, uniformity)

__all__ = [
    "COMPOSITE_WEIGHTS", "COVER_RADIUS_FACTOR", "FormationMetrics", "composite", "convergence_step", "cover_radius",
    "coverage", "formation_metrics", "min_separation", "nearest_neighbour_distance", "pattern_score", "uniformity",
]
