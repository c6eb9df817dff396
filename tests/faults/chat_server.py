"""A loopback OpenAI-compatible chat server whose answers a test scripts, and which can be down.

The port is bound at construction, so the decider can be configured with it, but nothing listens
(connections are refused, as with a server that is down) until `start()`. Each request gets the
next scripted answer: a string is the reply's content, a float a delay in seconds before "done()"
(to make the client time out).
"""

from __future__ import annotations

import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

DONE = "<ACTION>done()</ACTION>"


class ChatServer:
    """Scripted /v1/chat/completions on 127.0.0.1; `bodies` holds every request body received."""

    def __init__(self, script: list[str | float], then: str = DONE) -> None:
        self.script, self.then = list(script), then
        self.bodies: list[dict[str, Any]] = []
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args: Any) -> None:
                pass

            def do_POST(self) -> None:  # noqa: N802 - http.server's name
                server.bodies.append(json.loads(self.rfile.read(int(self.headers["Content-Length"]))))
                answer = server.script.pop(0) if server.script else server.then
                if isinstance(answer, float):
                    time.sleep(answer)
                    answer = DONE
                reply = {"choices": [{"message": {"role": "assistant", "content": answer}}],
                         "usage": {"prompt_tokens": 100, "completion_tokens": 10}}
                data = json.dumps(reply).encode()
                try:
                    self.send_response(200)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(data)))
                    self.end_headers()
                    self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the client timed out and left

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler, bind_and_activate=False)
        self.httpd.server_bind()
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        self.thread: threading.Thread | None = None

    def start(self) -> None:
        """Begin listening and answering (the server comes up)."""
        self.httpd.server_activate()
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def close(self) -> None:
        if self.thread is not None:
            self.httpd.shutdown()
        self.httpd.server_close()

    def prompt_text(self, index: int) -> str:
        """The text part of request `index`'s user message."""
        content = self.bodies[index]["messages"][-1]["content"]
        return content if isinstance(content, str) else " ".join(p["text"] for p in content if p["type"] == "text")
