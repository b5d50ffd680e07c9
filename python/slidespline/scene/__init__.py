"""Scene files: TOML descriptions of a world, its script and its scenery.

A scene file describes the world (timestep, gravity, solver, ...), the bodies, the constraints and
probes, the scripted interaction (keyframed paths for targets, enable/disable events, run length),
the scenery (eyelets, rings, ...) and how to draw it (``[view]``).  The format is documented in
``docs/scenes.md``.

Loading is strict: an unknown key, a wrong type, a missing field or an impossible value raises
:class:`SceneError` naming the file, the key path (``constraints[3].target``) and what was
expected.  The world is only returned once it is completely built.

This package adds no physics: it translates the file into calls of the public API and applies
the script between steps. One concern per module:

``checker``      SceneError and the typed accessors (file: key.path: message)
``schema``       key tables, the document and constraint checks (constraints per the registry)
``script_schema`` the [script] table: paths and events
``view_schema``  the [[scenery]] and [view] tables
``body_schema``  curve and surface bodies
``generators``   control points from line / circle / polyline / helix / plane generators
``build``        a validated spec -> a World and its handles
``script``       the Scene: paths and events applied between steps
``state``        a live World -> scene-file sections (what save writes)
``io``           shipped scenes, TOML reading, load_scene, scene_from_text, save_scene
"""

from __future__ import annotations

from .body_schema import BODY_KINDS, CURVE_KINDS, SURFACE_KINDS
from .checker import SceneError
from .constraint_schema import CONSTRAINT_TYPES
from .io import (
    SCENES_DIR,
    list_scenes,
    load_scene,
    parse_scene_text,
    save_scene,
    scene_descriptions,
    scene_from_text,
    scene_path,
)
from .schema import PATH_PROPERTIES, SCENERY_TYPES, SOLVERS
from .script import Scene, get_property, set_property
from .state import world_spec

__all__ = [
    "SceneError",
    "Scene",
    "load_scene",
    "save_scene",
    "list_scenes",
    "scene_descriptions",
    "scene_path",
    "scene_from_text",
    "parse_scene_text",
    "get_property",
    "set_property",
    "world_spec",
    "SCENES_DIR",
    "BODY_KINDS",
    "CURVE_KINDS",
    "SURFACE_KINDS",
    "CONSTRAINT_TYPES",
    "PATH_PROPERTIES",
    "SCENERY_TYPES",
    "SOLVERS",
]
