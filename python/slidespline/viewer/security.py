"""Who may drive the viewer, and which files it may touch.

A web page in any tab of the user's browser can open a websocket to ``127.0.0.1``: binding to
loopback alone does not keep foreign pages out.  Three locks, as Jupyter does:

* **Origin.**  A websocket handshake whose ``Origin`` is not the viewer's own page
  (``http://127.0.0.1:PORT``, ``http://localhost:PORT``, ``http://[::1]:PORT`` and the ``--host``
  given, if not loopback) is refused with HTTP 403 before any message is exchanged.  Browsers
  always send ``Origin`` on websocket handshakes and a page cannot forge it.
* **Token.**  A random token is drawn per launch and printed in the URL
  (``http://127.0.0.1:PORT/?token=...``).  A request for the page carrying the right token gets
  it back as a ``SameSite=Strict`` cookie (named after the port); every later HTTP request and
  the websocket handshake must carry the token (cookie, or ``?token=`` for a scripted client).
  Without it: 403.  Tokens are compared in constant time.
* **Paths.**  "Load file" and "Save as" resolve their path (``..`` and symlinks included) inside
  the working directory chosen at launch (``--root``) and refuse anything outside; an existing
  file is overwritten only when the user ticked "Overwrite".

The hook: viser serves HTTP and the websocket with ``websockets.asyncio.server.serve`` and
passes its own ``process_request`` (the static file server).  :func:`secured_serve` wraps that
callable for the one server being started, so every request meets :class:`AccessPolicy` first.
If viser ever stops calling ``serve`` that way, the viewer refuses to start (fails closed).
"""

from __future__ import annotations

import contextlib
import hmac
import http
import http.cookies
import ipaddress
import os
import secrets
import socket
import tempfile
import threading
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

__all__ = [
    "AccessPolicy",
    "PathPolicy",
    "PathRefused",
    "ViewerError",
    "check_bind",
    "is_loopback",
    "new_token",
    "secured_serve",
]

LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1")
WILDCARD_HOSTS = ("0.0.0.0", "::", "")


class ViewerError(Exception):
    """A user error when starting the viewer (bad host, port taken): one line, exit status 2."""


class PathRefused(ValueError):
    """A load / save path outside the working directory, or an unconfirmed overwrite."""


def is_loopback(host: str) -> bool:
    if host in ("localhost", "ip6-localhost"):
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def check_bind(host: str, port: int, allow_remote: bool) -> None:
    """Refuse a non-loopback host unless allowed (``--host`` given), and a port in use."""
    if not is_loopback(host) and not allow_remote:
        raise ViewerError(
            f"refusing to bind {host!r}: not a loopback address (pass --host {host} explicitly)"
        )
    if not 0 <= int(port) <= 65535:
        raise ViewerError(f"--port must be in 0..65535, got {port}")
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, int(port)))
        except OSError as e:
            if e.errno in (98, 48, 10048):  # EADDRINUSE on Linux / macOS / Windows
                raise ViewerError(
                    f"port {port} on {host} is already in use (choose another with --port)"
                ) from None
            raise ViewerError(f"cannot bind {host}:{port}: {e.strerror or e}") from None


def new_token() -> str:
    """A fresh per-launch token: 32 random bytes, URL-safe (256 bits of entropy)."""
    return secrets.token_urlsafe(32)


def _own_names() -> set[str]:
    """Names and addresses of this machine, for a server bound to every interface."""
    names = {socket.gethostname().lower(), socket.getfqdn().lower()}
    with contextlib.suppress(OSError):
        for info in socket.getaddrinfo(socket.gethostname(), None):
            names.add(str(info[4][0]).lower())
    return {n for n in names if n}


class AccessPolicy:
    """Origin and token checks of every HTTP request and websocket handshake.

    ``host`` is the address bound; the allowed origins are ``http://NAME:PORT`` for the loopback
    names, for ``host`` itself and, when ``host`` is a wildcard (``0.0.0.0``), for this machine's
    names and addresses.  PORT is the port the connection arrived on.
    """

    def __init__(self, host: str, token: str):
        if not token:
            raise ValueError("the viewer's token must be a non-empty string")
        self.token = token
        hosts = set(LOOPBACK_NAMES)
        h = host.strip("[]").lower()
        if h in WILDCARD_HOSTS:
            hosts |= _own_names()
        else:
            hosts.add(h)
        self.hosts = frozenset(hosts)
        self.refused = 0  # handshakes / requests refused so far (for the tests and the log)

    def cookie_name(self, port: int) -> str:
        # cookies are per host, not per port: two viewers on one machine must not share one
        return f"slidespline-token-{port}"

    def _token_ok(self, candidate: str | None) -> bool:
        return candidate is not None and hmac.compare_digest(
            candidate.encode("utf-8", "replace"), self.token.encode("utf-8")
        )

    def _request_token(self, request, port: int) -> tuple[str | None, bool]:
        """(token presented, whether it came in the query string)."""
        query = parse_qs(urlsplit(request.path).query)
        if "token" in query:
            return query["token"][0], True
        jar = http.cookies.SimpleCookie()
        with contextlib.suppress(http.cookies.CookieError):
            jar.load(request.headers.get("Cookie", ""))
        morsel = jar.get(self.cookie_name(port))
        return (morsel.value if morsel is not None else None), False

    def origin_ok(self, origin: str | None, port: int) -> bool:
        """Whether ``origin`` (the handshake's header) is one of the viewer's own pages."""
        if not origin:
            return False
        try:
            parts = urlsplit(origin)
            return (
                parts.scheme == "http"
                and (parts.hostname or "").lower() in self.hosts
                and parts.port == port
            )
        except ValueError:
            return False

    def check(self, request, port: int) -> tuple[str | None, bool]:
        """(reason to refuse or None, whether to set the token cookie on the response)."""
        token, in_query = self._request_token(request, port)
        if request.headers.get("Upgrade", "").lower() == "websocket":
            if not self.origin_ok(request.headers.get("Origin"), port):
                return (
                    f"websocket refused: Origin {request.headers.get('Origin')!r} is not the "
                    "viewer's own page",
                    False,
                )
            if not self._token_ok(token):
                return "websocket refused: missing or wrong token", False
            return None, False
        if not self._token_ok(token):
            return (
                "slidespline viewer: open the URL printed when the viewer started "
                "(it ends with ?token=...)",
                False,
            )
        return None, in_query

    def wrap(self, process_request):
        """``process_request`` for websockets' ``serve``: our checks, then viser's own."""

        def guarded(connection, request):
            port = int(connection.local_address[1])
            reason, set_cookie = self.check(request, port)
            if reason is not None:
                self.refused += 1
                return connection.respond(http.HTTPStatus.FORBIDDEN, reason + "\n")
            response = process_request(connection, request) if process_request else None
            if response is not None and set_cookie:
                response.headers["Set-Cookie"] = (
                    f"{self.cookie_name(port)}={self.token}; Path=/; HttpOnly; SameSite=Strict"
                )
            return response

        return guarded


_serve_lock = threading.Lock()


@contextlib.contextmanager
def secured_serve(policy: AccessPolicy):
    """While the block runs, every ``websockets.asyncio.server.serve`` call (viser's, from the
    server thread it starts) gets ``policy`` in front of its ``process_request``.  One viewer
    starts at a time (a lock).  Yields a list that holds one entry per hooked ``serve`` call:
    empty after the block means the hook missed and the server is NOT secured."""
    import websockets.asyncio.server as ws_server

    with _serve_lock:
        original = ws_server.serve
        hooked: list[int] = []

        def serve(*args, **kwargs):
            kwargs["process_request"] = policy.wrap(kwargs.get("process_request"))
            hooked.append(1)
            return original(*args, **kwargs)

        ws_server.serve = serve
        try:
            yield hooked
        finally:
            ws_server.serve = original


class PathPolicy:
    """Load and save by path only inside ``root`` (resolved once, at launch)."""

    def __init__(self, root):
        r = Path(os.fspath(root)).expanduser()
        if not r.is_dir():
            raise ViewerError(f"--root {str(root)!r} is not a directory")
        self.root = r.resolve()

    def resolve(self, text: str, what: str) -> Path:
        """The absolute path ``text`` names (relative to the root), refused unless inside the
        root after resolving ``..`` and every symlink."""
        text = str(text).strip()
        if not text:
            raise PathRefused(f"{what}: give a file name (inside {self.root})")
        p = Path(text)
        if not p.is_absolute():
            p = self.root / p
        real = p.resolve()  # follows symlinks (also dangling ones) and '..'
        if real != self.root and self.root not in real.parents:
            raise PathRefused(
                f"{what}: {text!r} is outside the working directory {self.root} (refused)"
            )
        return real

    def for_load(self, text: str) -> Path:
        path = self.resolve(text, "load")
        if not path.is_file():
            raise PathRefused(f"load: no such file {text!r} in {self.root}")
        return path

    def save(self, write, text: str, *, overwrite: bool) -> Path:
        """Write through ``write(tmp_path)`` to ``text`` inside the root.  Without ``overwrite``
        an existing file is refused; the final link is atomic (no file is half written, and
        a file appearing meanwhile is not clobbered)."""
        path = self.resolve(text, "save")
        if path.exists() and not overwrite:
            raise PathRefused(
                f"save: {path.name} already exists in {path.parent}; tick 'Overwrite' to replace it"
            )
        if not path.parent.is_dir():
            raise PathRefused(f"save: no directory {path.parent}")
        fd, tmp = tempfile.mkstemp(prefix=".slidespline-", suffix=".toml", dir=path.parent)
        os.close(fd)
        try:
            write(Path(tmp))
            if overwrite:
                os.replace(tmp, path)
            else:
                try:
                    os.link(tmp, path)
                except FileExistsError:
                    raise PathRefused(
                        f"save: {path.name} appeared in {path.parent}; tick 'Overwrite'"
                    ) from None
        finally:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        return path
