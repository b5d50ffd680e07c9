"""Per-step cost (thread CPU time) of the shipped ``cloth-drape`` scene (surfaces in contact,
bench/RESULTS.md "Surfaces in contact (session 4)"): falling and impact, at rest on the ball,
and the same cloth without obstacles. Run: ``.venv/bin/python bench/cloth_drape.py``."""

from __future__ import annotations

import os
import time

import slidespline as ss
from slidespline.scene import scene_from_text


def per_step(sc, n: int) -> float:
    t0 = time.thread_time()
    sc.advance(steps=n)
    return (time.thread_time() - t0) / n


def main() -> None:
    sc = ss.load_scene("cloth-drape")
    fall = per_step(sc, 300)
    sc.advance(steps=1700)
    rest = per_step(sc, 1000)
    live = len(sc.obstacles["ball"].contacts)
    cands = len(sc.world._core.contacts(None, True))
    path = os.path.join(os.path.dirname(ss.__file__), "scenes", "cloth-drape.toml")
    txt = open(path, encoding="utf-8").read()
    txt = txt[: txt.index("[[obstacles]]")] + txt[txt.index("[script]") :]
    free = per_step(scene_from_text(txt, "free.toml"), 1000)
    print(
        f"load {os.getloadavg()[0]:.1f}; cloth-drape, 7 x 7 bicubic (49 control points): "
        f"steps 0-300 (fall, impact) {fall * 1e3:.3f} ms/step; steps 2000-3000 (at rest, "
        f"{live} live contacts, {cands} candidates) {rest * 1e3:.3f} ms/step; "
        f"the same cloth without obstacles {free * 1e3:.3f} ms/step"
    )


if __name__ == "__main__":
    main()
