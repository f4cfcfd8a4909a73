"""``sdfc view``: a local web server for one scene file.

It serves one page (``page.page``) and follows the file: each save is built
again (``build.build``) and pushed to the open pages over server-sent
events, as new uniform values when the shader is the same, as a new shader
otherwise, or as the command line's error line, which the page shows over
its last good picture.  The page previews the panel's edits (``/preview``)
without writing anything; only ``/save`` writes, and only the scene file.

Security: the server listens on 127.0.0.1 unless told otherwise and checks
the Host header there (a page of another site that a DNS name points at
127.0.0.1 is refused); every request but the page's own assets needs the
run's token, a random string that only the page and the printed address
hold: the page (``/?token=``), the update stream and every request that
changes anything.  Another local user or another page in the browser cannot
read the page (no CORS headers, so no other origin can), so it cannot learn
the token.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import queue
import secrets
import signal
import sys
import threading
import webbrowser
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, urlsplit

import watchfiles

from ..core import files
from ..core.errors import SdfcError, UsageError, one_line
from . import build as builder
from . import jsontext
from .page import CSP as PAGE_CSP
from .page import page

DEFAULT_PORT = 8765
MAX_BODY = 1 << 20  # the panel's edits are small; refuse anything larger
LOOPBACK = ("127.0.0.1", "localhost", "::1")
# Page policy: its own script and style only, requests to this server only.
CSP = PAGE_CSP.replace("@CONNECT@", "'self'")


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:20]


class ViewServer:
    """The server of one scene file; ``start`` runs it in threads, ``close``
    stops it."""

    def __init__(self, path: str, host: str = "127.0.0.1", port: int = DEFAULT_PORT) -> None:
        self.source = str(path)
        self.path = Path(path).resolve()
        if not self.path.is_file():
            raise UsageError(f"{one_line(path)}: no such scene file")
        self.host = host
        self.token = secrets.token_urlsafe(24)
        self.options: dict[str, str] = {}
        self._lock = threading.RLock()   # the state below
        self._build_lock = threading.Lock()  # one build at a time (they are CPU-bound)
        self._clients: set[queue.Queue] = set()
        self._stop = threading.Event()
        self._version = 0
        self.text: str | None = None
        self.state: dict[str, Any] = {}
        self._good: dict[str, Any] | None = None  # the last good build, with its fragment
        self._sent_hash: str | None = None
        self.reload()
        try:
            self.httpd = ThreadingHTTPServer((host, port), _Handler)
        except OSError as exc:
            raise UsageError(f"--port {port}: cannot listen on {host}:{port}: "
                             f"{exc.strerror or exc} (--port 0 picks a free port)") from None
        self.httpd.daemon_threads = True
        self.httpd.view = self  # type: ignore[attr-defined]
        self.port = self.httpd.server_address[1]
        self._threads: list[threading.Thread] = []

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/?token={self.token}"

    @property
    def loopback(self) -> bool:
        return self.host in LOOPBACK or self.host.startswith("127.")

    # ------------------------------------------------------------ state
    def reload(self, text: str | None = None) -> bool:
        """Build the file again (or ``text``, just written) and push it to the
        pages; False if the file did not change."""
        with self._build_lock:
            try:
                if text is None:
                    text = files.read_text(self.path)
            except SdfcError as exc:
                self._publish(None, None, builder.error_line(exc))
                return True
            if text == self.text:
                return False
            base = _digest(text)
            try:
                doc = builder.read_doc(text, self.source)
                result = builder.build(text, self.source, None, self.options, doc)
                controls = builder.controls(doc)
            except Exception as exc:  # noqa: BLE001 - every failure is shown on the page
                self.text = text
                self._publish(base, None, builder.error_line(exc))
                return True
            self.text = text
            self._publish(base, (result, controls), None)
            return True

    def _publish(self, base: str | None, good: tuple | None, error: str | None) -> None:
        with self._lock:
            self._version += 1
            state: dict[str, Any] = {"type": "build" if good else "error",
                                     "id": self._version, "base": base, "error": error}
            if good:
                result, controls = good
                self._good = {"build": result, "controls": controls}
                sent = dict(result)
                if result["hash"] == self._sent_hash:
                    sent.pop("fragment")  # the pages have it: only the numbers move
                self._sent_hash = result["hash"]
                state.update(build=sent, controls=controls)
            else:
                state.update(build=None, controls=None)
            self.state = state
            message = _event(state)
            for q in list(self._clients):
                q.put(message)

    def snapshot(self) -> dict[str, Any]:
        """The state a page that connects now needs: the last good build (with
        its shader) and the current error, if any."""
        with self._lock:
            state = dict(self.state)
            if self._good is not None:
                state["build"] = self._good["build"]
                state["controls"] = self._good["controls"]
            return state

    # ------------------------------------------------------------ requests
    def preview(self, body: dict) -> tuple[int, dict]:
        """The build of the file with the page's edits, written nowhere."""
        edits, options = _edits(body.get("edits")), body.get("options") or {}
        if not isinstance(options, dict):
            return 400, {"type": "refused", "message": "options: expected an object"}
        with self._lock:
            text, base, version = self.text, self.state.get("base"), self._version
        if text is None or body.get("base") != base:
            return 409, {"type": "stale", "message": "the file changed; the page reloads it"}
        self.options = {k: v for k, v in options.items()
                        if k in ("tracer", "shading") and isinstance(v, str)}
        try:
            with self._build_lock:
                result = builder.build(text, self.source, edits, self.options)
        except Exception as exc:  # noqa: BLE001
            return 200, {"type": "error", "id": version, "message": builder.error_line(exc)}
        if result["hash"] == body.get("have"):
            result.pop("fragment")
        return 200, {"type": "build", "id": version, "build": result}

    def save(self, body: dict) -> tuple[int, dict]:
        """Write the page's edits into the scene file (atomically), keeping
        every other character of it; nothing is written if the result is not
        a valid scene or the file changed since the page read it."""
        edits = _edits(body.get("edits"))
        if not edits:
            return 400, {"saved": False, "message": "sdfc: nothing to save"}
        with self._build_lock:
            try:
                text = files.read_text(self.path)
            except SdfcError as exc:
                return 409, {"saved": False, "message": builder.error_line(exc)}
            if _digest(text) != body.get("base"):
                return 409, {"saved": False, "message": "sdfc: the file changed on disk since "
                             "the page read it; nothing was written (the page now shows the "
                             "file)"}
            try:
                new = jsontext.replace_numbers(text, edits)
                builder.build(new, self.source)
                files.write_text(self.path, new)
            except Exception as exc:  # noqa: BLE001
                return 422, {"saved": False, "message": builder.error_line(exc)}
        self.reload(new)
        return 200, {"saved": True, "base": _digest(new)}

    def subscribe(self) -> queue.Queue:
        q: queue.Queue = queue.Queue()
        with self._lock:
            self._clients.add(q)
        return q

    def unsubscribe(self, q: queue.Queue) -> None:
        with self._lock:
            self._clients.discard(q)

    # ------------------------------------------------------------ running
    def start(self) -> None:
        """Serve and watch in background threads."""
        for target in (self.httpd.serve_forever, self._watch):
            thread = threading.Thread(target=target, daemon=True, name=f"sdfc-view-{target}")
            thread.start()
            self._threads.append(thread)

    def close(self) -> None:
        self._stop.set()
        with self._lock:
            for q in self._clients:
                q.put(None)
        self.httpd.shutdown()
        self.httpd.server_close()

    def _watch(self) -> None:
        """Build again on every change of the scene file (an editor that saves
        by renaming a new file over it included: the folder is watched)."""
        def ours(_change: Any, name: str) -> bool:
            return Path(name) == self.path

        for _changes in watchfiles.watch(self.path.parent, watch_filter=ours, step=20,
                                         debounce=400, rust_timeout=300,
                                         stop_event=self._stop, raise_interrupt=False):
            if self._stop.is_set():
                break
            self.reload()


def _edits(value: Any) -> dict[str, int | float]:
    if not isinstance(value, dict):
        return {}
    return {str(k): v for k, v in value.items()}


def _event(state: dict) -> bytes:
    return f"id: {state['id']}\ndata: {json.dumps(state, separators=(',', ':'))}\n\n".encode()


class _Handler(BaseHTTPRequestHandler):
    server_version = "sdfc-view"
    protocol_version = "HTTP/1.1"

    @property
    def view(self) -> ViewServer:
        return self.server.view  # type: ignore[attr-defined]

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002
        pass  # a quiet terminal: errors reach the page

    def _send(self, status: int, body: bytes, kind: str, extra: dict | None = None) -> None:
        self.send_response(status)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header("Referrer-Policy", "no-referrer")
        self.send_header("X-Frame-Options", "DENY")
        for key, value in (extra or {}).items():
            self.send_header(key, value)
        self.end_headers()
        self.wfile.write(body)

    def _json(self, status: int, data: dict) -> None:
        self._send(status, json.dumps(data).encode(), "application/json")

    def _refuse(self, status: int, message: str) -> None:
        self._send(status, (message + "\n").encode(), "text/plain; charset=utf-8")

    def _host_ok(self) -> bool:
        if not self.view.loopback:
            return True
        host = (self.headers.get("Host") or "").lower()
        return host in {f"{name}:{self.view.port}" for name in
                        ("127.0.0.1", "localhost", "[::1]")}

    def _token_ok(self, given: str | None) -> bool:
        return given is not None and hmac.compare_digest(given.encode(), self.view.token.encode())

    def do_GET(self) -> None:  # noqa: N802
        if not self._host_ok():
            return self._refuse(403, "sdfc view: unknown host name")
        url = urlsplit(self.path)
        query = parse_qs(url.query)
        token = query.get("token", [None])[0]
        if url.path == "/favicon.ico":
            return self._send(204, b"", "image/x-icon")
        if url.path not in ("/", "/events"):
            return self._refuse(404, "sdfc view: not found")
        if not self._token_ok(token):
            return self._refuse(403, "sdfc view: open the address that `sdfc view` printed "
                                "(it carries this run's token)")
        if url.path == "/":
            title = f"{Path(self.view.source).name} (sdfc view)"
            text = page(self.view.snapshot(), title, self.view.token)
            return self._send(200, text.encode(), "text/html; charset=utf-8",
                              {"Content-Security-Policy": CSP})
        self._stream(query.get("have", [None])[0] or self.headers.get("Last-Event-ID"))

    def _stream(self, have: str | None) -> None:
        self.send_response(200)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.end_headers()
        q = self.view.subscribe()
        try:
            state = self.view.snapshot()
            if str(state.get("id")) != str(have):
                self.wfile.write(_event(state))
                self.wfile.flush()
            while not self.view._stop.is_set():
                try:
                    message = q.get(timeout=15)
                except queue.Empty:
                    message = b": keep-alive\n\n"
                if message is None:
                    break
                self.wfile.write(message)
                self.wfile.flush()
        except OSError:
            pass  # the page went away
        finally:
            self.view.unsubscribe(q)
            self.close_connection = True

    def do_POST(self) -> None:  # noqa: N802
        if not self._host_ok():
            return self._refuse(403, "sdfc view: unknown host name")
        origin = self.headers.get("Origin")
        if origin is not None and origin != f"http://{self.headers.get('Host')}":
            return self._refuse(403, "sdfc view: requests from other pages are refused")
        if not self._token_ok(self.headers.get("X-Sdfc-Token")):
            return self._refuse(403, "sdfc view: missing or wrong token")
        route = {"/preview": self.view.preview, "/save": self.view.save}.get(self.path)
        if route is None:
            return self._refuse(404, "sdfc view: not found")
        if not (self.headers.get("Content-Type") or "").startswith("application/json"):
            return self._refuse(415, "sdfc view: expected application/json")
        try:
            length = int(self.headers.get("Content-Length") or 0)
        except ValueError:
            length = -1
        if not 0 <= length <= MAX_BODY:
            return self._refuse(413, "sdfc view: request too large")
        try:
            body = json.loads(self.rfile.read(length) or b"{}")
        except ValueError:
            return self._refuse(400, "sdfc view: expected a JSON object")
        if not isinstance(body, dict):
            return self._refuse(400, "sdfc view: expected a JSON object")
        status, data = route(body)
        self._json(status, data)


def run(path: str, host: str = "127.0.0.1", port: int = DEFAULT_PORT,
        open_browser: bool = True) -> None:
    """Serve ``path`` until interrupted (Ctrl-C or SIGTERM)."""
    server = ViewServer(path, host, port)
    server.start()
    print(f"sdfc view: {one_line(path)} at {server.url}", flush=True)
    if not server.loopback:
        print("sdfc view: warning: listening beyond this machine: whoever has the address "
              "above can edit the scene file", file=sys.stderr, flush=True)
    print("sdfc view: Ctrl-C stops", file=sys.stderr, flush=True)
    if open_browser:
        webbrowser.open(server.url)
    stop = threading.Event()
    previous = signal.signal(signal.SIGTERM, lambda *_: stop.set())
    try:
        while not stop.wait(0.5):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, previous)
        server.close()
