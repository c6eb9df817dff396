"""A loopback OpenAI-compatible chat server whose answers a test scripts, and which can be down.

The port is bound at construction, so the decider can be configured with it, but nothing listens
(connections are refused, as with a server that is down) until `start()`. Each request gets the
next scripted answer: a string is the reply's content, a float a delay in seconds before "done()"
(to make the client time out), a `Reply` any status, body and headers (a malformed reply, an
HTTP error, a redirect), and bytes are written to the socket as the whole answer (broken HTTP).
"""

from __future__ import annotations

import dataclasses
import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

DONE = "<ACTION>done()</ACTION>"


@dataclasses.dataclass(frozen=True)
class Reply:
    """An answer sent as scripted: `status`, `body` as is, and extra `headers` (e.g. a Location)."""

    status: int
    body: bytes = b""
    headers: tuple[tuple[str, str], ...] = ()

    @classmethod
    def of_json(cls, value: Any) -> Reply:
        """A 200 answer with `value` as its JSON body."""
        return cls(200, json.dumps(value).encode(), (("Content-Type", "application/json"),))


def chat_reply(content: str) -> Reply:
    """A well-formed chat completion answering `content`."""
    return Reply.of_json({"choices": [{"message": {"role": "assistant", "content": content}}],
                          "usage": {"prompt_tokens": 100, "completion_tokens": 10}})


class ChatServer:
    """Scripted /v1/chat/completions on 127.0.0.1.

    `bodies` holds every POST body received, `requests` every request's (method, headers), GETs
    included (what a client that follows a redirect sends).
    """

    def __init__(self, script: list[str | float | Reply | bytes], then: str = DONE) -> None:
        self.script, self.then = list(script), then
        self.bodies: list[dict[str, Any]] = []
        self.requests: list[tuple[str, dict[str, str]]] = []
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args: Any) -> None:
                pass

            def do_POST(self) -> None:  # noqa: N802 - http.server's name
                server.bodies.append(json.loads(self.rfile.read(int(self.headers["Content-Length"]))))
                self.answer()

            def do_GET(self) -> None:  # noqa: N802 - http.server's name
                self.answer()

            def answer(self) -> None:
                server.requests.append((self.command, dict(self.headers)))
                answer = server.script.pop(0) if server.script else server.then
                if isinstance(answer, float):
                    time.sleep(answer)
                    answer = DONE
                try:
                    if isinstance(answer, bytes):
                        self.wfile.write(answer)
                        return
                    reply = chat_reply(answer) if isinstance(answer, str) else answer
                    self.send_response(reply.status)
                    for name, value in reply.headers:
                        self.send_header(name, value)
                    self.send_header("Content-Length", str(len(reply.body)))
                    self.end_headers()
                    self.wfile.write(reply.body)
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the client timed out and left

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler, bind_and_activate=False)
        self.httpd.server_bind()
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        self.thread: threading.Thread | None = None

    def start(self) -> None:
        """Begin listening and answering (the server comes up)."""
        self.httpd.server_activate()
        self.thread = threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
        self.thread.start()

    def close(self) -> None:
        if self.thread is not None:
            self.httpd.shutdown()
        self.httpd.server_close()

    def prompt_text(self, index: int) -> str:
        """The text part of request `index`'s user message."""
        content = self.bodies[index]["messages"][-1]["content"]
        return content if isinstance(content, str) else " ".join(p["text"] for p in content if p["type"] == "text")
