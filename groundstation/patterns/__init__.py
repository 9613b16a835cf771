"""Patterns as signed distance functions in torch (paper, Density-Guided Swarm Pattern Control).

    from groundstation.patterns import Pattern, build_pattern, inside_lattice, pattern_area, LIBRARY_NAMES
    a = build_pattern({"name": "A", "centre": [0, 0]}, agents=30)   # 18 m^2 (30 x 0.6 m^2)
    phi = a.sdf(positions)                                          # [..., 2] -> [...], negative inside
"""

from groundstation.patterns.describe import ALLOWED_KEYS, build_pattern
from groundstation.patterns.lattice import (DEFAULT_SPACING, elastic_scale, inside_lattice, lattice_points,
                                            pattern_area, sized_to_area)
from groundstation.patterns.library import LIBRARY_NAMES, SIZE_MEANING, LibraryShape, canonical_name, library_shape
from groundstation.patterns.pattern import (Intersection, Outline, Pattern, Transformed, Union, intersection, moving_sdf,
                                            union)
from groundstation.patterns.primitives import Arc, Box, Capsule, Circle, Polygon, Ring

__all__ = [
    "ALLOWED_KEYS", "DEFAULT_SPACING", "LIBRARY_NAMES", "SIZE_MEANING",
    "Arc", "Box", "Capsule", "Circle", "Intersection", "LibraryShape", "Outline", "Pattern", "Polygon", "Ring", "Transformed", "Union",
    "build_pattern", "canonical_name", "elastic_scale", "inside_lattice", "intersection", "lattice_points",
    "library_shape", "moving_sdf", "pattern_area", "sized_to_area", "union",
]
