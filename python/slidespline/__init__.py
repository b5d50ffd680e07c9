"""slidespline: dynamic spline curves with fixed and sliding (smooth) constraints.

After Lenoir et al., *Smooth constraints for spline variational modeling* (2004).
All physics runs in the Rust engine (``slidespline._core``); this package gives it
handles, scenes, pictures and a command line.
"""

from ._api import (
    Cloth,
    ConflictWarning,
    Constraint,
    CurvatureSliding,
    Curve,
    CurveShape,
    DoubleSliding,
    FixedControlPoint,
    FixedPoint,
    Link,
    Probe,
    RunningKnot,
    SlidingPoint,
    Springs,
    Surface,
    SurfaceShape,
    Suture,
    SutureNormal,
    TangentSliding,
    World,
    bspline,
    bspline_surface,
    catmull_rom,
    catmull_rom_surface,
    uniform_bspline,
    uniform_bspline_surface,
)
from .scene import Scene, SceneError, list_scenes, load_scene, save_scene

__version__ = "0.1.0"

__all__ = [
    "Cloth",
    "Link",
    "Surface",
    "SurfaceShape",
    "Suture",
    "SutureNormal",
    "bspline_surface",
    "catmull_rom_surface",
    "uniform_bspline_surface",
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
