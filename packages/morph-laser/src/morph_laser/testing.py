"""A real HTTP server on loopback that speaks the chat-completions protocol and answers from
a script: grids as text, HTTP errors, slow answers, non-JSON. For tests (this package's,
codesign's, a user's pipeline) that must never need a real model or the network."""

from __future__ import annotations

import json
import threading
import time
from collections import deque
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer


class ChatServer:
    """``with ChatServer() as server:`` then ``server.url`` (a base URL ending in ``/v1``).

    ``script`` items: ``("answer", text)``, ``("status", code)``, ``("slow", seconds, text)``,
    ``("garbage",)``. When the script is empty, ``default`` answers (an ``answer`` item).
    ``port`` 0 takes a free port."""

    def __init__(
        self, script=(), default=("answer", "I cannot help with that."), port: int = 0
    ) -> None:
        self.script = deque(script)
        self.default = default
        self.requests: list[dict] = []
        self.lock = threading.Lock()
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args) -> None:  # keep the test output clean
                pass

            def do_GET(self) -> None:
                if self.path.endswith("/models"):
                    self._json(200, {"object": "list", "data": [{"id": "scripted"}]})
                else:
                    self._json(404, {"error": "not found"})

            def do_POST(self) -> None:
                length = int(self.headers.get("Content-Length", 0))
                body = json.loads(self.rfile.read(length) or b"{}")
                with server.lock:
                    server.requests.append(
                        {"path": self.path, "body": body, "headers": dict(self.headers)}
                    )
                    item = server.script.popleft() if server.script else server.default
                if item[0] == "status":
                    self._json(item[1], {"error": {"message": "scripted failure"}})
                elif item[0] == "garbage":
                    self._raw(200, b"<html>not json</html>")
                else:
                    if item[0] == "slow":
                        time.sleep(item[1])
                    text = item[-1]
                    self._json(
                        200,
                        {
                            "id": "chatcmpl-test",
                            "object": "chat.completion",
                            "model": body.get("model"),
                            "choices": [
                                {
                                    "index": 0,
                                    "message": {"role": "assistant", "content": text},
                                    "finish_reason": "stop",
                                }
                            ],
                        },
                    )

            def _json(self, code: int, data: dict) -> None:
                self._raw(code, json.dumps(data).encode())

            def _raw(self, code: int, payload: bytes) -> None:
                try:
                    self.send_response(code)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(payload)))
                    self.end_headers()
                    self.wfile.write(payload)
                except (BrokenPipeError, ConnectionResetError):  # the client timed out
                    pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", port), Handler)
        self.httpd.daemon_threads = True
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)

    def __enter__(self) -> ChatServer:
        self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()
