"""Pictures: a PNG, a strip and a short GIF are valid, of the expected size and not blank."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from slidespline import render
from slidespline.cli import main
from slidespline.scene import load_scene


def _not_blank(img):
    a = np.asarray(img.convert("RGB"), dtype=float)
    assert a.std() > 5.0
    # some red (control point crosses) and some dark (curve) pixels
    red = (a[..., 0] > 180) & (a[..., 1] < 90) & (a[..., 2] < 90)
    dark = a.sum(axis=-1) < 200
    assert red.sum() > 20 and dark.sum() > 100
    return a


def test_png_final_frame(tmp_path):
    sc = load_scene("fixed-vs-sliding")
    sc.advance(0.2)
    p = render.render_png(sc, tmp_path / "f.png")
    with Image.open(p) as img:
        assert img.format == "PNG"
        w, h = img.size
        assert 600 <= w <= 1200 and 150 <= h <= 1000
        _not_blank(img)


def test_view_size_controls_image_size(tmp_path):
    sc = load_scene("direct-edit")
    sc.spec["view"]["size"] = [5.0, 3.0]
    sc.spec["view"]["dpi"] = 100
    p = render.render_png(sc, tmp_path / "d.png")
    with Image.open(p) as img:
        assert img.size == (500, 300)
        _not_blank(img)


def test_strip_and_gif_from_cli(tmp_path, capsys):
    png, gif = tmp_path / "strip.png", tmp_path / "anim.gif"
    code = main(
        [
            "run",
            "shoelace",
            "--duration",
            "0.2",
            "--png",
            str(png),
            "--strip",
            "0,0.1,0.2",
            "--gif",
            str(gif),
            "--fps",
            "25",
            "-q",
        ]
    )
    assert code == 0, capsys.readouterr().err
    with Image.open(png) as img:
        w, h = img.size
        assert h > 1.2 * w  # a wide, flat scene: the three panels are stacked
        _not_blank(img)
    with Image.open(gif) as img:
        assert img.format == "GIF"
        assert img.n_frames == 6  # 0.2 s at 25 frames per simulated second, both ends
        size = img.size
        img.seek(img.n_frames - 1)
        _not_blank(img)
        assert size[0] >= 400 and size[1] >= 100


def test_projection_auto_plane():
    pts = np.array([[0, 0, 0], [1, 0.01, 0.0], [0.5, 0.0, -0.4]])
    proj = render.Projection.for_scene({}, (0, 0, -9.81), pts)
    np.testing.assert_allclose(proj.right, [1, 0, 0])
    np.testing.assert_allclose(proj.up, [0, 0, 1])
    proj = render.Projection.for_scene({"plane": "yz"}, (0, 0, 0), pts)
    np.testing.assert_allclose(proj([[1.0, 2.0, 3.0]]), [[2.0, 3.0]])


@pytest.mark.parametrize("name", ["hanging-knot", "suture", "spiral-lace", "double-sliding"])
def test_every_scene_draws(tmp_path, name):
    sc = load_scene(name)
    p = render.render_png(sc, tmp_path / f"{name}.png")
    with Image.open(p) as img:
        _not_blank(img)


def test_png_of_a_surface_scene(tmp_path):
    sc = load_scene("suture-tissue")
    sc.advance(0.3)
    sc.spec["view"]["size"] = [6.0, 4.0]
    sc.spec["view"]["dpi"] = 100
    p = render.render_png(sc, tmp_path / "s.png")
    with Image.open(p) as img:
        assert img.format == "PNG" and img.size == (600, 400)
        a = _not_blank(img)
    # the tissue's shaded mesh (a pinkish colour) covers a good part of the picture
    pink = (a[..., 0] > 150) & (a[..., 1] > 100) & (a[..., 2] > 80) & (a[..., 0] - a[..., 2] > 25)
    assert pink.mean() > 0.1


def test_frame_colours_follow_the_one_palette():
    """Curves and surfaces are numbered separately, in file order, through style's palette
    (render and viewer read the colour from the frame)."""
    from slidespline.frame import capture
    from slidespline.style import CURVE_COLORS, SURFACE_COLORS, body_color

    sc = load_scene("suture-tissue")
    frame = capture(sc)
    curves = [b for b in sc.spec["bodies"] if not b["kind"].endswith("_surface")]
    surfaces = [b for b in sc.spec["bodies"] if b["kind"].endswith("_surface")]
    assert [c["color"] for c in frame["curves"]] == [
        b.get("color", CURVE_COLORS[i % len(CURVE_COLORS)]) for i, b in enumerate(curves)
    ]
    assert [s["color"] for s in frame["surfaces"]] == [
        b.get("color", SURFACE_COLORS[i % len(SURFACE_COLORS)]) for i, b in enumerate(surfaces)
    ]
    assert body_color(None, len(CURVE_COLORS), surface=False) == CURVE_COLORS[0]
    assert render.capture is capture


def test_bounds_cover_every_point_of_the_frame():
    from slidespline.geometry import bounds, frame_points

    sc = load_scene("tissue-on-stake")
    frame = render.capture(sc)
    centre, size = bounds(frame)
    pts = frame_points(frame)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    np.testing.assert_array_equal(centre, 0.5 * (lo + hi))
    assert size == max(float(np.max(hi - lo)), 1e-3)
    # the stake's tip and the surface's control net are part of what is shown
    tip = next(it for it in frame["scenery"] if it["type"] == "stake")["tip"]
    assert np.all(pts.max(axis=0) >= tip)
