"""Reading and writing scene files: shipped scenes, TOML parsing, load, save."""

from __future__ import annotations

import os
import re
from pathlib import Path

from . import limits as L
from .checker import SceneError, _Checker, _nesting
from .schema import _WORLD_KEYS, _validate
from .script import Scene
from .state import _spec_from_world

try:  # Python >= 3.11
    import tomllib as _toml
except ModuleNotFoundError:  # pragma: no cover - Python < 3.11
    import tomli as _toml

SCENES_DIR = Path(__file__).resolve().parents[1] / "scenes"


def scene_path(name_or_path) -> Path:
    """Resolve a shipped scene name or a file path to a path (SceneError if neither)."""
    p = Path(os.fspath(name_or_path))
    try:
        if p.exists() or p.suffix == ".toml" or len(p.parts) > 1:
            if not p.is_file():
                raise SceneError(f"{L.clip(str(p))}: no such scene file")
            return p
    except OSError as e:  # e.g. a name longer than the file system allows
        raise SceneError(f"{L.clip(str(p))}: cannot read: {e.strerror or e}") from None
    shipped = SCENES_DIR / f"{p.name}.toml"
    if shipped.is_file():
        return shipped
    raise SceneError(
        f"unknown scene {L.echo(str(name_or_path))} (shipped scenes: {', '.join(list_scenes())}; "
        "to load a file, give its path)"
    )


def list_scenes() -> list[str]:
    """Names of the scenes shipped with the package (sorted)."""
    if not SCENES_DIR.is_dir():
        return []
    return sorted(p.stem for p in SCENES_DIR.glob("*.toml"))


def scene_descriptions() -> dict[str, str]:
    """Shipped scene name -> one-line description (read from the files, no world built)."""
    out = {}
    for name in list_scenes():
        try:
            data = _read_toml(SCENES_DIR / f"{name}.toml")
            out[name] = str(data.get("scene", {}).get("description", ""))
        except SceneError as e:
            out[name] = f"(invalid: {e})"
    return out


def _read_toml(path: Path) -> dict:
    try:
        size = path.stat().st_size
        if size > L.MAX_FILE_BYTES:  # before reading: the parse costs ~20x the file in memory
            raise SceneError(
                f"{path}: at most {L.MAX_FILE_BYTES} bytes in a scene file, got {size}"
            )
        with path.open("rb") as f:
            raw = f.read(L.MAX_FILE_BYTES + 1)  # the file may grow between stat and read
    except OSError as e:
        raise SceneError(f"{path}: cannot read: {e.strerror or e}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise SceneError(f"{path}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    return _parse(text, str(path))


def _parse(text: str, source: str) -> dict:
    """TOML text -> a document within the size and nesting limits, else SceneError."""
    if len(text) > L.MAX_FILE_BYTES:
        raise SceneError(f"{source}: at most {L.MAX_FILE_BYTES} characters in a scene, got more")
    n = sum(text.count(c) for c in "[{=,")
    if n > L.MAX_TOKENS:  # before parsing: each value costs the parser 30-150 bytes
        raise SceneError(
            f"{source}: at most {L.MAX_TOKENS} values ('[', '{{', '=' and ',' characters), got {n}"
        )
    deep = f"{source}: arrays and tables nested deeper than {L.MAX_NESTING} levels"
    try:
        data = _toml.loads(text)
    except _toml.TOMLDecodeError as e:
        raise SceneError(f"{source}: invalid TOML: {L.clip(str(e), 200)}") from None
    except RecursionError:  # the parser recurses once per level: refused as too deep
        raise SceneError(deep) from None
    if _nesting(data) > L.MAX_NESTING:
        raise SceneError(deep)
    return data


def _duration(value) -> float:
    """A run length given to load_scene (or --duration), checked as ``script.duration``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(f"duration: expected a number, got {type(value).__name__}")
    v = float(value)
    if not (0 < v <= L.MAX_TIME):
        raise SceneError(f"duration: expected a time > 0 and <= {L.MAX_TIME:g} s, got {v!r}")
    return v


def parse_scene_text(text: str, source: str = "<string>") -> dict:
    """Validate TOML text and return the normalised spec (no world is built)."""
    if not isinstance(text, str):
        raise TypeError(f"text: expected a str, got {type(text).__name__}")
    return _validate(_parse(text, source), _Checker(source))


def load_scene(path_or_name, *, duration: float | None = None) -> Scene:
    """Load a scene file (a path) or a shipped scene (a name, see :func:`list_scenes`).

    ``duration`` overrides the script's run length.  Raises :class:`SceneError` with the file,
    key path and expectation for any invalid content.
    """
    if isinstance(path_or_name, Scene):
        raise TypeError("load_scene() takes a path or a scene name, not a Scene")
    path = scene_path(path_or_name)
    data = _read_toml(path)
    spec = _validate(data, _Checker(str(path)))
    if duration is not None:
        spec["script"]["duration"] = _duration(duration)
    if not spec["scene"].get("name"):
        spec["scene"]["name"] = path.stem
    return Scene(spec, str(path))


def scene_from_text(text: str, source: str = "<string>") -> Scene:
    """Build a Scene from TOML text (same rules as :func:`load_scene`)."""
    return Scene(parse_scene_text(text, source), source)


def save_scene(scene_or_world, path) -> Path:
    """Write the CURRENT state of a Scene (or a bare World) as a scene file.

    Loading the file again gives the same control points, velocities, free parameters, active
    flags, targets and time.  Returns the path written.
    """
    import tomli_w

    if isinstance(scene_or_world, Scene):
        spec = scene_or_world.current_spec()
    else:
        spec = _spec_from_world(scene_or_world)
    doc = _spec_to_toml(spec)
    path = Path(os.fspath(path))
    text = _compact_arrays(tomli_w.dumps(doc, multiline_strings=False))
    header = "# slidespline scene (written by save_scene; format: docs/scenes.md)\n"
    path.write_text(header + text, encoding="utf-8")
    return path


_NUM = r"-?(?:\d[\d_]*(?:\.\d+)?(?:[eE][+-]?\d+)?|inf|nan)"
_FLAT_ARRAY = re.compile(r"\[\n(?:[ \t]*" + _NUM + r",\n)+[ \t]*\]")


def _compact_arrays(text: str) -> str:
    """tomli_w writes one number per line; put each array of plain numbers on one line."""

    def join(m):
        nums = [x.strip().rstrip(",") for x in m.group(0)[1:-1].split("\n") if x.strip()]
        return "[" + ", ".join(nums) + "]"

    return _FLAT_ARRAY.sub(join, text)


def _spec_to_toml(spec: dict) -> dict:
    """Order keys for a readable file and drop empty sections."""
    doc: dict = {}
    doc["scene"] = spec["scene"]
    doc["world"] = _ordered(spec["world"], _WORLD_KEYS)
    doc["bodies"] = [_ordered(b, _BODY_ORDER) for b in spec["bodies"]]
    for k in ("constraints", "probes"):
        if spec[k]:
            doc[k] = [_ordered(c, _CONSTRAINT_ORDER) for c in spec[k]]
    if spec.get("obstacles"):
        doc["obstacles"] = spec["obstacles"]  # obstacle_spec writes them in canonical order
    script = {"duration": spec["script"]["duration"]}
    for k in ("paths", "events"):
        if spec["script"][k]:
            script[k] = spec["script"][k]
    doc["script"] = script
    if spec["scenery"]:
        doc["scenery"] = spec["scenery"]
    if spec["view"]:
        doc["view"] = spec["view"]
    return doc


_BODY_ORDER = (
    "name",
    "kind",
    "degree",
    "knots",
    "mass",
    "density",
    "stretch_stiffness",
    "poisson",
    "bend_stiffness",
    "radius",
    "thickness",
    "stretch",
    "bend",
    "damping",
    "springs",
    "cloth",
    "color",
    "points",
    "grid",
    "state",
)
_CONSTRAINT_ORDER = (
    "type",
    "name",
    "body",
    "a",
    "b",
    "at_a",
    "at_b",
    "slide_a",
    "slide_b",
    "thread",
    "tissue",
    "sliding",
    "suture",
    "index",
    "uv",
    "s",
    "s1",
    "s2",
    "anchor",
    "target",
    "tangent",
    "curvature",
    "axes",
    "direction_only",
    "on_exit",
    "kink",
    "stiffness",
    "active",
)


def _ordered(d: dict, order) -> dict:
    """Canonical key order so that saving the same state always writes the same text."""
    out = {k: d[k] for k in order if k in d}
    out.update({k: v for k, v in d.items() if k not in out})
    return out
