"""The *Record* button: what the user did, saved to share.

While recording, every drawn frame whose simulated time moved is kept twice: a row of a
``slidespline.record.Recorder`` (the ``.npz`` record ``slidespline run --record`` writes:
control points, velocities, free parameters, residuals, energies per frame; ``load_record``
reads it) and a ``slidespline.frame.capture`` (plain arrays).  *Stop* writes
``NAME-recording-K.npz`` in the viewer's root at once and renders ``NAME-recording-K.gif``
from the captures (``render.render_gif``, the pictures ``render`` draws) in a background
thread: matplotlib never runs under the scene's lock nor in the simulation thread.  A scene
switch, or a constraint added or deleted (the record's columns are fixed), stops the
recording; so does reaching ``MAX_FRAMES``.
"""

from __future__ import annotations

import shutil
import tempfile
import threading
from pathlib import Path

from ..record import Recorder
from ..render import render_gif

MAX_FRAMES = 3000  # frames kept at most (100 s at 30 frames per second)
GIF_FPS = 20.0  # frames per second of the GIF (the captures are sub-sampled to it)


class Recording:
    """One recording of one scene: ``add(scene, frame)`` per drawn frame, then ``save``."""

    def __init__(self, scene, version: int, frame_period: float):
        self.scene = scene
        self.version = version  # the viewer's object-list version the columns belong to
        self.recorder = Recorder(scene)
        self.frames: list = []
        self.frame_period = frame_period  # wall seconds between drawn frames
        self.last_time = None

    def __len__(self) -> int:
        return len(self.frames)

    def add(self, scene, frame: dict) -> None:
        """Keep this frame if the simulated time moved since the last one."""
        if frame["time"] == self.last_time:
            return
        self.last_time = frame["time"]
        self.recorder(scene)
        self.frames.append(frame)

    def save(self, paths, name: str) -> tuple[Path, Path, threading.Thread]:
        """Write the record now and start the GIF's rendering; returns (npz path, gif path,
        the rendering thread).  The names are the first ``name-recording-K`` free in the
        root (``paths``: the viewer's PathPolicy)."""
        k = 1
        while any((paths.root / f"{name}-recording-{k}{ext}").exists() for ext in (".npz", ".gif")):
            k += 1
        stem = f"{name}-recording-{k}"
        npz = paths.save(lambda tmp: _via_named(tmp, ".npz", self.recorder.save), f"{stem}.npz",
                         overwrite=False)  # fmt: skip
        step = max(1, round(1.0 / (GIF_FPS * self.frame_period)))
        frames = self.frames[::step]
        view = dict(self.scene.view)
        gravity = tuple(self.scene.spec["world"]["gravity"])
        gif = paths.root / f"{stem}.gif"

        def render() -> None:
            paths.save(
                lambda tmp: _via_named(
                    tmp, ".gif", lambda p: render_gif(view, frames, p, fps=GIF_FPS, gravity=gravity)
                ),
                f"{stem}.gif",
                overwrite=False,
            )

        thread = threading.Thread(target=render, name="slidespline-gif", daemon=True)
        thread.start()
        return npz, gif, thread


def _via_named(tmp: Path, suffix: str, write) -> None:
    """``write`` to a file whose name ends with ``suffix`` (NumPy and Pillow choose the format
    by the name), copied to ``tmp``."""
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / f"recording{suffix}"
        write(path)
        shutil.copyfile(path, tmp)
