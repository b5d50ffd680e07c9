"""Size and range limits of scene files (documented in ``docs/scenes.md``, "Limits").

Every count is checked before anything of that size is allocated (a generator's ``n`` before
the points are made, a file's size before it is read), so a short file cannot make the loader
take gigabytes. The limits are far above what the shipped scenes use (at most 90 control points
per curve, 7 x 7 per surface, 17 constraints, 16 scenery items, 3 spring samples) and cover
every scene a laptop steps at interactive rates; the Python API (``ss.bspline``,
``World.add_curve``) has no count limit (bench/run.py builds 100 000-point curves through it).

Measured on the 2-core CI machine (``/usr/bin/time``, build plus 20 steps): a 100 000-point
curve with springs of 3 samples per span peaks at 237 MB and 0.8 s; a 316 x 316 surface with
cloth at 256 MB and 0.8 s; the same curve with 32 samples per span took 1.6 GB, hence the
budget on spring samples below.
"""

from __future__ import annotations

MAX_FILE_BYTES = 16 * 2**20
"""A scene file is at most 16 MiB (a saved 100 000-point curve with its state is about 13 MiB);
checked before the file is read, so parsing a file costs at most a few hundred MB."""

MAX_TOKENS = 2_000_000
"""At most two million ``[``, ``{``, ``=`` and ``,`` characters in a file: an upper bound on its
values (every array element but the last is followed by a comma, every key by ``=``), counted
in the raw text before parsing (inside strings too). Without it 16 MiB of ``[],`` took 880 MB
and 16 MiB of ``0,`` 12.7 s to parse; a saved 100 000-point curve has about 1.2 million."""

MAX_NESTING = 12
"""Arrays and tables nested at most 12 deep, the document itself counted (the deepest value
of the format, ``bodies[0].state.control_points[i][j][k]`` of a surface, is 7 deep)."""

MAX_STRING = 4096
"""Characters in any string value (descriptions, notes, titles)."""

MAX_NAME = 64
"""Characters in a name (bodies, constraints, probes, scenery) and a colour."""

MAX_ECHO = 80
"""Characters of an input value quoted back in an error message (longer ones end with ...)."""

MAX_BODIES = 100
MAX_CONTROL_POINTS = 100_000
"""Control points of one body (curve ``n``, surface ``nu * nv``) and of all bodies together."""
MAX_SPRING_SAMPLES = 500_000
"""Discrete spring samples of a body: ``samples * n`` for a curve, ``samples**2 * nu * nv`` for
cloth (the engine's spring memory grows with it, about 500 bytes per sample)."""
MAX_SAMPLES = 16
"""``springs.samples`` and ``cloth.samples`` (samples per span)."""
MAX_DEGREE = 9
"""The engine's largest B-spline degree (``crates/slidespline/src/basis``, ``MAX_DEGREE``)."""
MAX_CONSTRAINTS = 10_000
MAX_SURFACE_CONSTRAINTS = 200
MAX_SURFACE_LOAD = 2_000_000
"""Constraints on surfaces: at most 200 in a scene, and, per surface, (constraints on it) x
(its control points) at most 2e6. The engine's solve with surface constraints grows much faster
than with curve ones (measured, 3 steps: 200 SlidingPoints on a 100 x 100 patch 4.1 s at
285 MB; 1 000 on 100 x 100 10.6 s at 520 MB; 500 on 141 x 141 22 s at 810 MB; 1 000 on
316 x 316 and 10 000 on 10 x 10 went past 2.5 GB; 3 000 on 7 x 7 took 17 s per step), while
3 000 SlidingPoints on a 10 000-point curve take 0.19 s. The shipped scenes have at most 12
on a 7 x 7 patch."""
MAX_COUPLINGS = 1_000
"""Constraints joining two bodies (Link): at most 1 000. Measured, 3 steps on 100 curves of
1 000 points: 200 Links 1.5 s at 465 MB, 1 000 Links 2.1 s at 543 MB, 3 000 Links 10.6 s at
854 MB."""
MAX_SEARCH_SAMPLES = 20_000_000
"""Samples of the engine's closest-point searches at build time, summed over the constraints
that give a target but no parameter (a SlidingPoint without ``s``/``uv``): 32 per span of a
curve, 256 per span pair of a surface (``crates/slidespline/src/body``, closest_parameter).
Measured 0.19 us per sample: at most ~4 s. Without it 10 000 eyelets on a 100 000-point lace
would take ~1.5 h to build; the shipped scenes need at most 46 000."""
MAX_PROBES = 1_000
MAX_OBSTACLES = 1_000
"""``[[obstacles]]`` tables. Contact detection visits every (knot span, obstacle) pair each
step (a broad phase of one distance per pair), so 1 000 obstacles and a 1 000-point curve cost
about 10^6 distances per step (milliseconds); the shipped scenes have at most 5."""
MAX_SCENERY = 10_000
MAX_PATHS = 1_000
MAX_KEYS = 100_000
"""Keyframes of one script path, and script events in total."""
MAX_STRIP = 100
"""Times in ``view.strip``."""
MAX_ARRAY = 200_000
"""Any other array (polyline vertices, scenery polylines, knots)."""

MAX_COORDINATE = 1e6
"""Largest ``|x|`` of a point, vector, target or size (m): lengths and energies of such points
stay finite (``1e308`` gave ``length nan``)."""
MAX_NUMBER = 1e12
"""Largest ``|x|`` of any other number (masses, stiffnesses, damping, angles, ...)."""
MAX_TIME = 1e6
"""Largest time (s): ``world.time``, ``script.duration``, path and event times, ``--duration``."""
MIN_TIMESTEP = 1e-9
MAX_TIMESTEP = 1.0
"""``world.timestep`` in [1e-9, 1] s: the step count of any run (at most 1e15) stays an integer
and no shipped stiffness is stable anywhere near 1 s (the stability check against the bodies'
stiffness is the engine's)."""
MAX_FPS = 1000.0
MIN_FPS = 1e-3
"""``view.fps`` and ``--fps`` in [1e-3, 1000] frames per simulated second (the GIF writer needs
a frame duration of a few milliseconds to hours)."""
MAX_RECORD_RATE = 1e6
MIN_RECORD_RATE = 1e-3
MAX_DPI = 1200
MAX_FIGURE_INCHES = 100.0
MAX_PIXELS = 100_000_000
"""``view.size`` times ``view.dpi``: width x height of a picture at most 1e8 pixels."""
MAX_VIEW_SAMPLES = 100_000
MAX_SURFACE_SAMPLES = 1_000
MAX_SURFACE_LINES = 1_000


def clip(text: str, limit: int = MAX_ECHO) -> str:
    """``text`` cut to ``limit`` characters, the cut marked with an ellipsis."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def echo(value) -> str:
    """``repr(value)`` for an error message, at most MAX_ECHO characters."""
    return clip(repr(value))
