"""Serve one replay page over HTTP on this machine: ``aero-pin view RESULT`` without ``--html``.

The page is the same self-contained page ``--html`` writes (the run's title, its legend, the
time-series panels under the 3D view): served, it needs no file and no network beyond this
machine. :class:`PageServer` binds the loopback interface on the first free port at or after
the one asked for and answers ``/`` with the page, ``/favicon.ico`` with nothing (so a
browser's console shows no error) and anything else with 404. It runs in a thread of this
process and stops with it.
"""

from __future__ import annotations

import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

from aero_pin.viewer.server import HOST, next_free_port

PAGE_PATHS = ("/", "/index.html")


class PageServer:
    """One page, served on ``http://127.0.0.1:<port>/`` until :meth:`stop`.

    Attributes:
        port: the port it listens on.
        url: the address to open.
    """

    def __init__(self, page_html: str, port: int) -> None:
        body = page_html.encode("utf-8")

        class Handler(BaseHTTPRequestHandler):
            def do_GET(self) -> None:  # noqa: N802 (the standard library's name)
                path = self.path.split("?", 1)[0]
                if path in PAGE_PATHS:
                    self.send_response(HTTPStatus.OK)
                    self.send_header("Content-Type", "text/html; charset=utf-8")
                    self.send_header("Content-Length", str(len(body)))
                    self.end_headers()
                    self.wfile.write(body)
                elif path == "/favicon.ico":
                    self.send_response(HTTPStatus.NO_CONTENT)
                    self.end_headers()
                else:
                    self.send_error(HTTPStatus.NOT_FOUND)

            def log_message(self, format: str, *args) -> None:  # noqa: A002 (the base's name)
                """Quiet: the command's own lines are what its user reads."""

        self.port = next_free_port(port)
        self._httpd = ThreadingHTTPServer((HOST, self.port), Handler)
        self._thread = threading.Thread(target=self._httpd.serve_forever, daemon=True)
        self._thread.start()
        self.url = f"http://{HOST}:{self.port}/"

    def stop(self) -> None:
        """Stop serving and free the port."""
        self._httpd.shutdown()
        self._httpd.server_close()
        self._thread.join(timeout=5)

    def is_running(self) -> bool:
        """Whether the serving thread is alive."""
        return self._thread.is_alive()
