"""slidespline: dynamic spline curves with fixed and sliding (smooth) constraints.

After Lenoir et al., *Smooth constraints for spline variational modeling* (2004).
All physics runs in the Rust engine (``slidespline._core``); this package gives it
handles (``shapes``, ``world``, ``bodies``, ``constraints``, ``probe``), one registry of the
constraint kinds (``registry``), scenes (``scene``), pictures (``frame``, ``render``) and a
command line (``cli``) and parameter sweeps (``sweep``).
"""

from . import sweep  # slidespline.sweep(scene, {...}) runs a sweep (docs/sweeps.md)
from ._core import DivergenceError
from .batch import Batch
from .bodies import Curve, Surface
from .constraints import (
    Constraint,
    CurvatureSliding,
    DoubleSliding,
    FixedControlPoint,
    FixedPoint,
    Link,
    RunningKnot,
    SlidingPoint,
    Suture,
    SutureNormal,
    TangentSliding,
)
from .obstacles import Box, Capsule, Contact, Cylinder, Obstacle, Plane, Sphere, Torus
from .probe import Probe
from .scene import Scene, SceneError, list_scenes, load_scene, save_scene
from .shapes import (
    Cloth,
    CurveShape,
    Springs,
    SurfaceShape,
    bspline,
    bspline_surface,
    catmull_rom,
    catmull_rom_surface,
    uniform_bspline,
    uniform_bspline_surface,
)
from .world import ConflictWarning, World

__version__ = "0.1.0"


def view(world_or_scene=None, **kwargs):
    """The interactive browser viewer on a World built in Python (obstacles included), a Scene
    or a scene name / file (``docs/viewer.md``); ``block=False`` returns the running viewer."""
    from .viewer.launch import view as _view  # viser only when asked for

    return _view(world_or_scene, **kwargs)


__all__ = [
    "Batch",
    "DivergenceError",
    "view",
    "Box",
    "Capsule",
    "Contact",
    "Cylinder",
    "Obstacle",
    "Plane",
    "Sphere",
    "Torus",
    "uniform_bspline_surface",
    "catmull_rom_surface",
    "bspline_surface",
    "SutureNormal",
    "Suture",
    "SurfaceShape",
    "Surface",
    "Link",
    "Cloth",
    "ConflictWarning",
    "Constraint",
    "Curve",
    "CurveShape",
    "CurvatureSliding",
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
    "uniform_bspline",
    "Scene",
    "SceneError",
    "list_scenes",
    "load_scene",
    "save_scene",
    "sweep",
]
