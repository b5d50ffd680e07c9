"""slidespline: dynamic spline curves with fixed and sliding (smooth) constraints.

After Lenoir et al., *Smooth constraints for spline variational modeling* (2004).
All physics runs in the Rust engine (``slidespline._core``); this package gives it
handles, scenes, pictures and a command line.
"""

from ._api import (
    ConflictWarning,
    Constraint,
    CurvatureSliding,
    Curve,
    CurveShape,
    DoubleSliding,
    FixedControlPoint,
    FixedPoint,
    Probe,
    RunningKnot,
    SlidingPoint,
    Springs,
    TangentSliding,
    World,
    bspline,
    catmull_rom,
    uniform_bspline,
)
from .scene import Scene, SceneError, list_scenes, load_scene, save_scene

__version__ = "0.1.0"

__all__ = [
    "ConflictWarning",
    "Constraint",
    "Scene",
    "SceneError",
    "CurvatureSliding",
    "Curve",
    "CurveShape",
    "DoubleSliding",
    "FixedControlPoint",
    "FixedPoint",
    "Probe",
    "RunningKnot",
    "SlidingPoint",
    "Springs",
    "TangentSliding",
    "World",
    "bspline",
    "catmull_rom",
    "list_scenes",
    "load_scene",
    "save_scene",
    "uniform_bspline",
]
