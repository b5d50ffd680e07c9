"""Starting the viewer: ``run_viewer`` (Python) and ``slidespline view`` / ``python -m
slidespline.viewer`` (command line).

    python -m slidespline.viewer [SCENE] [--host H] [--port P] [--root DIR] [--open]

The URL printed carries the per-launch token (``http://127.0.0.1:PORT/?token=...``); the
page opened without it, or a websocket from another origin, is refused (``security.py``).
"""

from __future__ import annotations

import argparse
import socket
import sys
import time

from ..scene import Scene, SceneError, load_scene
from .app import DEFAULT_SCENE, FPS, Viewer
from .security import (
    AccessPolicy,
    ViewerError,
    check_bind,
    is_loopback,
    new_token,
    secured_serve,
)
from .worldscene import WorldScene


def run_viewer(
    scene: str | Scene | None = None,
    host: str = "127.0.0.1",
    port: int = 8080,
    open_browser: bool = False,
    *,
    allow_remote: bool = False,
    block: bool = True,
    max_substeps: int = 4000,
    fps: float = FPS,
    verbose: bool = True,
    root=None,
    token: str | None = None,
    on_frame=None,
) -> Viewer:
    """Serve the viewer on ``http://host:port`` showing ``scene`` (a name, path, Scene, or a
    ``slidespline.World`` built in Python, obstacles included; default: the shoelace).
    ``on_frame(world, t)``, if given, is called under the viewer's lock before each frame's
    steps (e.g. to move a kinematic obstacle).  ``block=False`` returns the running
    :class:`Viewer` (call ``.stop()``; its ``.url`` holds the token); otherwise serves until
    Ctrl-C.  A non-loopback ``host`` needs ``allow_remote=True`` (``--host`` given
    explicitly).  ``root`` (default: the current directory) is the only directory the page may
    load from or save to; ``token`` (default: a fresh random one) must be in the URL.  Raises
    :class:`ViewerError` if the port is taken, the host is refused or the root is not a
    directory."""
    import viser

    import slidespline as ss

    if isinstance(scene, ss.World):
        scene = WorldScene(scene)
    if isinstance(scene, Scene):
        sc, label = scene, scene.name
    else:
        label = DEFAULT_SCENE if scene is None else str(scene)
        sc = load_scene(label)
    check_bind(host, port, allow_remote)
    policy = AccessPolicy(host, new_token() if token is None else token)
    if not is_loopback(host):
        print(
            f"warning: serving on {host}: anyone who can reach this machine and has the URL "
            "(with its token) can control the viewer",
            file=sys.stderr,
        )
    with secured_serve(policy) as hooked:
        server = viser.ViserServer(host=host, port=port, verbose=False)
    if not hooked:  # fail closed: never serve a viewer without its checks
        server.stop()
        raise ViewerError("cannot secure viser's websocket server (unsupported viser version)")
    if port and server.get_port() != port:  # viser moves to the next port silently
        server.stop()
        raise ViewerError(f"port {port} on {host} is already in use (choose another with --port)")
    shown = "127.0.0.1" if host in ("0.0.0.0", "::", "") else host
    shown = f"[{shown}]" if ":" in shown else shown
    url = f"http://{shown}:{server.get_port()}/?token={policy.token}"
    try:
        viewer = Viewer(
            server, sc, label, max_substeps=max_substeps, fps=fps, root=root, url=url,
            on_frame=on_frame,
        )  # fmt: skip
    except Exception:
        server.stop()
        raise
    viewer.access = policy
    if verbose:
        print(f"slidespline viewer on {url}  (scene: {sc.name}; Ctrl-C to stop)", flush=True)
        if host in ("0.0.0.0", "::", ""):
            print(
                f"  from other machines: http://{socket.getfqdn()}:{server.get_port()}/?token=..."
            )
    if open_browser:
        import webbrowser

        webbrowser.open(url)
    if not block:
        return viewer
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        viewer.stop()
    return viewer


def view(world_or_scene=None, *, port: int = 8080, open_browser: bool = True, **kwargs) -> Viewer:
    """``ss.view(world)``: serve the viewer on a World built in Python (or a Scene, a scene
    name or file), open a browser tab, serve until Ctrl-C.  ``block=False`` returns the
    running :class:`Viewer`; other keywords as :func:`run_viewer` (``on_frame``, ``host``,
    ``root``, ...)."""
    return run_viewer(world_or_scene, port=port, open_browser=open_browser, **kwargs)


def add_view_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``view`` command to an argparse subparsers object (``slidespline view``)."""
    p = subparsers.add_parser(
        "view",
        help="interactive browser viewer",
        description="Serve an interactive viewer of a scene in the browser (viser).",
    )
    add_arguments(p)
    p.set_defaults(func=view_main)
    return p


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", nargs="?", default=None, help=f"scene name or file ({DEFAULT_SCENE})")
    p.add_argument(
        "--host",
        default=None,
        help="address to bind (default 127.0.0.1; a non-loopback address must be explicit)",
    )
    p.add_argument("--port", type=int, default=8080, help="port (default 8080)")
    p.add_argument(
        "--root",
        default=None,
        help="the only directory the page may load scene files from and save them to "
        "(default: the current directory)",
    )
    p.add_argument("--open", action="store_true", dest="open_browser", help="open a browser")
    p.add_argument("--max-substeps", type=int, default=4000, help="steps per frame at most")


def view_main(args) -> int:
    """Run ``slidespline view`` from parsed arguments; returns the exit status (2 on errors)."""
    host = args.host if args.host is not None else "127.0.0.1"
    try:
        run_viewer(
            args.scene,
            host=host,
            port=args.port,
            open_browser=args.open_browser,
            allow_remote=args.host is not None,
            max_substeps=getattr(args, "max_substeps", 4000),
            root=getattr(args, "root", None),
        )
    except (ViewerError, SceneError) as e:
        print(f"slidespline view: error: {e}", file=sys.stderr)
        return 2
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m slidespline.viewer", description=__doc__)
    add_arguments(p)
    return view_main(p.parse_args(argv))
