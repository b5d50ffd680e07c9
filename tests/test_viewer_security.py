"""Issue 9 §1: no web page but the viewer's own can drive it; no file outside its root.

Raw clients (``websockets``, ``urllib``) against a viewer served in this process on a free
loopback port; no browser.  A refused websocket must fail at the handshake (HTTP 403), so that
not one viser message is exchanged; a correct client, built the same way, gets messages (the
control that the refusal is the check's doing).
"""

from __future__ import annotations

import os
import urllib.error
import urllib.request
from urllib.parse import urlsplit

import pytest
import viser
import websockets.exceptions
import websockets.sync.client
from slidespline.scene import load_scene
from slidespline.viewer import PathRefused, ViewerError, run_viewer

SUBPROTOCOL = f"viser-v{viser.__version__}"  # what viser's own client offers
TIMEOUT = 10.0  # seconds for a handshake or a first message on a loaded 2-core machine


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    return tmp_path_factory.mktemp("viewer-root")


@pytest.fixture(scope="module")
def viewer(root):
    v = run_viewer("direct-edit", port=0, block=False, verbose=False, fps=10, root=root)
    yield v
    v.stop()


def _port(viewer) -> int:
    return viewer.server.get_port()


def _token(viewer) -> str:
    return urlsplit(viewer.url).query.removeprefix("token=")


def _own_origin(viewer) -> str:
    return f"http://127.0.0.1:{_port(viewer)}"


def _handshake(viewer, *, origin: str | None, token: str | None):
    """Open a websocket like viser's client does; returns the connection (caller closes)."""
    query = "" if token is None else f"/?token={token}"
    headers = {} if origin is None else {"Origin": origin}
    return websockets.sync.client.connect(
        f"ws://127.0.0.1:{_port(viewer)}{query}",
        additional_headers=headers,
        subprotocols=[SUBPROTOCOL],
        open_timeout=TIMEOUT,
    )


def _refused_status(viewer, **kw) -> int:
    refused = viewer.access.refused
    with pytest.raises(websockets.exceptions.InvalidStatus) as info:
        _handshake(viewer, **kw).close()
    assert viewer.access.refused == refused + 1, "the refusal was not the access policy's"
    return info.value.response.status_code


def test_viewer_accepts_its_own_page_with_the_token(viewer):
    # the control for the refusals below: same client, right origin and token
    with _handshake(viewer, origin=_own_origin(viewer), token=_token(viewer)) as ws:
        assert ws.subprotocol == SUBPROTOCOL
        first = ws.recv(timeout=TIMEOUT)
    assert isinstance(first, bytes) and len(first) > 0, "no viser message after the handshake"
    # localhost is the viewer's own page too
    with _handshake(viewer, origin=f"http://localhost:{_port(viewer)}", token=_token(viewer)):
        pass


def test_viewer_refuses_foreign_origin(viewer):
    token = _token(viewer)
    port = _port(viewer)
    for origin in (
        "http://evil.example",
        f"http://evil.example:{port}",  # DNS rebinding: a foreign name on the viewer's port
        "http://127.0.0.1:1",  # another local service's page
        f"https://127.0.0.1:{port}",
        "null",  # sandboxed iframes, file:// pages
        None,  # no Origin at all: not a browser page of the viewer
    ):
        assert _refused_status(viewer, origin=origin, token=token) == 403, origin
    assert viewer.server.get_clients() == {}


def test_viewer_refuses_missing_token(viewer):
    origin = _own_origin(viewer)
    assert _refused_status(viewer, origin=origin, token=None) == 403
    assert _refused_status(viewer, origin=origin, token="guess") == 403
    assert _refused_status(viewer, origin=origin, token=_token(viewer)[:-1]) == 403
    assert viewer.server.get_clients() == {}


def test_viewer_page_needs_the_token_and_sets_its_cookie(viewer):
    base = f"http://127.0.0.1:{_port(viewer)}/"
    with pytest.raises(urllib.error.HTTPError) as info:
        urllib.request.urlopen(base, timeout=TIMEOUT)
    assert info.value.code == 403
    assert "?token=" in info.value.read().decode()
    with urllib.request.urlopen(viewer.url, timeout=TIMEOUT) as r:
        assert r.status == 200
        assert b"<html" in r.read().lower()
        cookie = r.headers["Set-Cookie"]
    assert f"slidespline-token-{_port(viewer)}={_token(viewer)}" in cookie
    assert "HttpOnly" in cookie and "SameSite=Strict" in cookie
    # the browser's later requests carry the cookie instead of the query
    req = urllib.request.Request(base, headers={"Cookie": cookie.split(";")[0]})
    with urllib.request.urlopen(req, timeout=TIMEOUT) as r:
        assert r.status == 200


def test_viewer_tokens_differ_per_launch(viewer, root):
    other = run_viewer("direct-edit", port=0, block=False, verbose=False, fps=10, root=root)
    try:
        assert _token(other) != _token(viewer)
        assert len(_token(other)) >= 32
        # the other viewer's token does not open this one
        assert _refused_status(viewer, origin=_own_origin(viewer), token=_token(other)) == 403
    finally:
        other.stop()


def test_viewer_remote_host_requires_the_token_too(root):
    v = run_viewer(
        "direct-edit",
        host="0.0.0.0",
        port=0,
        allow_remote=True,
        block=False,
        verbose=False,
        fps=10,
        root=root,
    )
    try:
        assert _refused_status(v, origin=_own_origin(v), token=None) == 403
        with _handshake(v, origin=_own_origin(v), token=_token(v)) as ws:
            assert len(ws.recv(timeout=TIMEOUT)) > 0
    finally:
        v.stop()


# --------------------------------------------------------------------------------------------
# paths: only inside the root


def test_viewer_save_refuses_path_outside_root(viewer, root, tmp_path_factory):
    outside = tmp_path_factory.mktemp("outside")
    (root / "out-link").symlink_to(outside, target_is_directory=True)
    (root / "file-link.toml").symlink_to(outside / "target.toml")
    attempts = {
        "../escaped.toml": root.parent / "escaped.toml",
        str(outside / "absolute.toml"): outside / "absolute.toml",
        "out-link/through-dir-link.toml": outside / "through-dir-link.toml",
        "file-link.toml": outside / "target.toml",
        "sub/../../escaped2.toml": root.parent / "escaped2.toml",
    }
    for text, where in attempts.items():
        with pytest.raises(PathRefused, match="outside the working directory"):
            viewer.save_file(text)
        assert not where.exists(), f"{text!r} wrote {where}"
    # what the Save button does: the refusal is shown, nothing raised
    viewer.guarded(lambda: viewer.save_file("../escaped.toml"))
    title, body, color = viewer.notices[-1]
    assert color == "red" and "outside the working directory" in body
    assert sorted(p.name for p in outside.iterdir()) == []


def test_viewer_save_writes_inside_root(viewer, root):
    path = viewer.save_file("inside.toml")
    assert path == (root / "inside.toml").resolve()
    assert load_scene(path).name == "direct-edit"
    assert not [p for p in root.iterdir() if p.name.startswith(".slidespline-")], "temp left"


def test_viewer_save_refuses_overwrite_without_confirmation(viewer, root):
    keep = root / "keep.toml"
    keep.write_text("# mine\n", encoding="utf-8")
    with pytest.raises(PathRefused, match="already exists"):
        viewer.save_file("keep.toml")
    assert keep.read_text(encoding="utf-8") == "# mine\n"
    viewer.save_file("keep.toml", overwrite=True)
    assert load_scene(keep).name == "direct-edit"


def test_viewer_load_refuses_path_outside_root(viewer, root, tmp_path_factory):
    outside = tmp_path_factory.mktemp("outside-load")
    foreign = outside / "foreign.toml"
    viewer.save(foreign)  # a valid scene file, from Python (trusted): any path
    (root / "load-link.toml").symlink_to(foreign)
    for text in (str(foreign), "load-link.toml", os.path.relpath(foreign, root)):
        with pytest.raises(PathRefused, match="outside the working directory"):
            viewer.load_file(text)
    viewer.save_file("ok.toml", overwrite=True)
    viewer.load_file("ok.toml")
    assert viewer.read(lambda sc: sc.name) == "direct-edit"


def test_viewer_root_must_be_a_directory(tmp_path):
    with pytest.raises(ViewerError, match="not a directory"):
        run_viewer(None, port=0, block=False, verbose=False, root=tmp_path / "missing")


def test_viewer_refuses_to_start_when_the_hook_misses(monkeypatch, root):
    # fail closed: if viser ever stops starting its server through websockets' serve(), the
    # checks are not in front of it and the viewer must not serve at all
    import contextlib

    import slidespline.viewer.launch as launch

    @contextlib.contextmanager
    def missed(policy):
        yield []  # as if viser's serve() call had not gone through the hook

    monkeypatch.setattr(launch, "secured_serve", missed)
    with pytest.raises(ViewerError, match="cannot secure"):
        run_viewer("direct-edit", port=0, block=False, verbose=False, root=root)
