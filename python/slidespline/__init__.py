"""slidespline: dynamic spline curves with fixed and sliding (smooth) constraints.

After Lenoir et al., *Smooth constraints for spline variational modeling* (2004).
All physics runs in the Rust engine (``slidespline._core``); this package gives it
handles, scenes, pictures and a command line.
"""

from . import _api
from ._api import *  # noqa: F403  (the handles; their list is _api.__all__)
from .scene import Scene, SceneError, list_scenes, load_scene, save_scene

__version__ = "0.1.0"

__all__ = [*_api.__all__, "Scene", "SceneError", "list_scenes", "load_scene", "save_scene"]
