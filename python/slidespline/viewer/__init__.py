"""Interactive browser viewer (viser): watch and edit a scene while the engine minimises its
energy.  See ``docs/viewer.md``.

    python -m slidespline.viewer [SCENE] [--host H] [--port P] [--root DIR] [--open]

One module per concern:

* ``launch``   -- ``run_viewer`` and the command line;
* ``security`` -- origin and token checks of the websocket, paths confined to ``--root``;
* ``app``      -- :class:`Viewer`: the scene shown, scene switches, drawing, recording;
* ``actions``  -- what user actions in the 3-D view do (drags, gizmos, clicks, grabs);
* ``loop``     -- the real-time simulation thread;
* ``nodes``    -- the 3-D scene graph (viser nodes of the bodies, scenery, ground, gizmos);
* ``overlays`` -- its markers, names, arrows, probes, obstacles and contacts;
* ``meshes``   -- the colours and meshes they are drawn with;
* ``gui``      -- the control panel;
* ``sliders``  -- its parameter sliders;
* ``readouts`` -- its live numbers and plot;
* ``picking``  -- click rays to curve points;
* ``edits``    -- scene bookkeeping of interactive edits.
"""

from .app import Viewer
from .launch import add_view_parser, main, run_viewer, view_main
from .security import PathRefused, ViewerError

__all__ = [
    "PathRefused",
    "Viewer",
    "ViewerError",
    "add_view_parser",
    "main",
    "run_viewer",
    "view_main",
]
