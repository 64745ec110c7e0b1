"""Geometry of the leg: muscle paths (length, moment arms, Hessian) for any muscle set."""

from ._extremes import path_extremes
from .paths import (
    MuscleGeometry,
    MusclePaths,
    attachment_points,
    muscle_paths,
    path_arrays,
    paths_from_geometry,
)

__all__ = ["MuscleGeometry", "MusclePaths", "attachment_points", "muscle_paths",
           "path_arrays", "path_extremes", "paths_from_geometry"]
