"""The live page's server: the standard library's ThreadingHTTPServer with Server-Sent Events.

That is enough here: the data flow one way (samples to the page: an SSE stream, which
browsers reconnect by themselves), the few commands the other way are small POSTs, and a
live run has one or a few local viewers, one thread each. No asset comes from elsewhere:
the page and the plotting library (plotly.js, as the ``plotly`` PyPI package ships it)
are served from this machine, so the page works without internet access.
"""
from __future__ import annotations

import json
import threading
import time
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path

from ..errors import ScenarioError

PAGE = Path(__file__).with_name("page.html")
MESSAGE_INTERVAL_S = 0.25  # the page's update period: new samples are sent in batches


def plotly_js() -> bytes:
    """plotly.min.js from the installed ``plotly`` package (its package_data)."""
    return resources.files("plotly").joinpath("package_data", "plotly.min.js").read_bytes()


class LiveServer:
    """Serves one LiveSession on ``host:port`` (port 0: a free one) in a daemon thread."""

    def __init__(self, session, host: str = "127.0.0.1", port: int = 8765):
        self.session = session
        handler = type("Handler", (_Handler,), {"session": session, "assets": {}})
        try:
            self.httpd = ThreadingHTTPServer((host, port), handler)
        except OSError as error:
            raise ScenarioError(f"--live: cannot serve on {host}:{port}: {error.strerror or error} "
                                f"(--port 0 picks a free port)") from None
        self.httpd.daemon_threads = True
        host, port = self.httpd.server_address[:2]
        self.url = f"http://{host}:{port}/"
        session.url = self.url
        self._thread = threading.Thread(target=self.httpd.serve_forever, name="nfad-live", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self.session.finish()
        self.httpd.shutdown()
        self.httpd.server_close()
        self._thread.join(timeout=10)


class _Handler(BaseHTTPRequestHandler):
    session = None
    assets: dict = {}
    protocol_version = "HTTP/1.1"

    def log_message(self, format, *args):  # no access log on the terminal of the run
        pass

    def _send(self, status, body: bytes, kind: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _json(self, status, data) -> None:
        self._send(status, json.dumps(data).encode(), "application/json")

    def do_GET(self):
        path = self.path.split("?")[0]
        if path in ("/", "/index.html"):
            self._send(HTTPStatus.OK, PAGE.read_bytes(), "text/html; charset=utf-8")
        elif path == "/plotly.min.js":
            if "plotly" not in self.assets:
                self.assets["plotly"] = plotly_js()
            self._send(HTTPStatus.OK, self.assets["plotly"], "text/javascript; charset=utf-8")
        elif path == "/info":
            self._json(HTTPStatus.OK, self.session.describe())
        elif path == "/events":
            self._events()
        else:
            self._json(HTTPStatus.NOT_FOUND, {"error": f"no page {path}"})

    def do_POST(self):
        if self.path.split("?")[0] != "/command":
            return self._json(HTTPStatus.NOT_FOUND, {"error": f"no command endpoint {self.path}"})
        try:
            length = int(self.headers.get("Content-Length") or 0)
            data = json.loads(self.rfile.read(length) or b"{}")
            if not isinstance(data, dict):
                raise ScenarioError("a command is a JSON object {action, control, value}")
            self.session.command(data.get("action"), data.get("control"), data.get("value"))
        except (ValueError, ScenarioError) as error:  # json's errors are ValueErrors
            return self._json(HTTPStatus.BAD_REQUEST, {"error": str(error)})
        self._json(HTTPStatus.OK, {"ok": True})

    def _events(self):
        """The SSE stream: a message with the new samples (and state) as they come."""
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.send_header("Connection", "close")
        self.end_headers()
        self.close_connection = True
        cursor = 0
        try:
            while True:
                sent = time.monotonic()
                cursor, message = self.session.snapshot(cursor, timeout=MESSAGE_INTERVAL_S)
                self.wfile.write(b"data: " + json.dumps(message).encode() + b"\n\n")
                self.wfile.flush()
                if message["state"] not in ("running", "paused", "stopping") and not message["samples"]:
                    return
                # at most one message per interval: a message per step (100 a second at 10x real
                # time) kept headless Chromium's main thread busy redrawing the plots on this
                # 2-core machine, so that the page stopped answering for minutes
                time.sleep(max(0.0, sent + MESSAGE_INTERVAL_S - time.monotonic()))
        except (BrokenPipeError, ConnectionResetError):  # the page was closed
            return
