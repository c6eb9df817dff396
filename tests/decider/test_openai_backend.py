"""The OpenAI-compatible backend over real HTTP on loopback.

llama-cpp-python's own server (`python -m llama_cpp.server`) is used when its extras
(fastapi, uvicorn, sse-starlette, pydantic-settings) are installed; otherwise those tests
skip, saying so. The rest run against a small stdlib HTTP server on 127.0.0.1 that answers
/v1/chat/completions with the real SmolLM2 GGUF (llama.cpp in process), or with scripted
failures to exercise timeouts, retries and error handling.
"""

import base64
import importlib.util
import json
import re
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import cv2
import numpy as np
import pytest

from localnav_ros.decider import (
    DeciderConfig,
    DeciderError,
    LlamaCppConfig,
    OpenAIConfig,
    ResponseFormat,
    make_backend,
)
from tests.faults.chat_server import ChatServer, Reply

OBJECTS = {6: "fridge", 12: "sofa"}
ROOMS = {1: "kitchen"}
SHORT = ResponseFormat(history_max_chars=24, reasoning_max_chars=48)


class _Server:
    """A loopback chat-completions server; `script` lists what each request gets."""

    def __init__(self, answer, api_key=""):
        self.answer = answer  # body dict -> (status, reply dict), or a delay to time out
        self.api_key = api_key
        self.bodies = []
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args):
                pass

            def do_POST(self):
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                server.bodies.append(body)
                if server.api_key and self.headers.get("Authorization") != f"Bearer {server.api_key}":
                    status, reply = 401, {"error": "bad key"}
                elif self.path != "/v1/chat/completions":
                    status, reply = 404, {"error": self.path}
                else:
                    status, reply = server.answer(body, len(server.bodies))
                data = json.dumps(reply).encode()
                try:
                    self.send_response(status)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(data)))
                    self.end_headers()
                    self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the client gave up (timeout test)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


def _backend(url, **options):
    config = OpenAIConfig(base_url=url, backoff_s=0.01, **options)
    return make_backend(DeciderConfig(backend="openai", openai=config, response=SHORT))


def _reply(content):
    return 200, {"choices": [{"message": {"role": "assistant", "content": content}}],
                 "usage": {"prompt_tokens": 11, "completion_tokens": 5}}


@pytest.fixture(scope="module")
def llama_server(smollm_path):
    """The stdlib server answering with the real GGUF, honouring the grammar extension."""
    import llama_cpp

    from localnav_ros.decider.llama_loading import load_llama

    llm = load_llama(LlamaCppConfig(model_path=str(smollm_path), n_ctx=1024))
    lock = threading.Lock()

    def answer(body, _):
        text_only = [
            {"role": m["role"], "content": m["content"] if isinstance(m["content"], str)
             else " ".join(p["text"] for p in m["content"] if p["type"] == "text")}
            for m in body["messages"]
        ]
        grammar = llama_cpp.LlamaGrammar.from_string(body["grammar"], verbose=False) if "grammar" in body else None
        with lock:
            reply = llm.create_chat_completion(
                messages=text_only, grammar=grammar, max_tokens=body["max_tokens"], seed=body["seed"],
                temperature=body["temperature"], top_p=body["top_p"], top_k=body.get("top_k", 40),
                min_p=body.get("min_p", 0.05), repeat_penalty=body.get("repeat_penalty", 1.0),
            )
        return 200, reply

    server = _Server(answer)
    yield server
    server.close()
    llm.close()


@pytest.mark.slow
def test_a_decision_over_http_with_the_grammar_is_valid(llama_server, episode_prompt):
    backend = _backend(llama_server.url, llama_cpp_extensions=True)
    result = backend.decide(episode_prompt("a sofa", OBJECTS, ROOMS))
    assert result.valid, (result.raw_text, result.invalid_reason)
    assert result.backend == "openai" and result.prompt_tokens > 0 and result.generated_tokens > 0
    body = llama_server.bodies[-1]
    assert body["top_k"] == 20 and body["min_p"] == 0.0 and "object-id" in body["grammar"]


def test_images_travel_as_png_data_urls_and_cloud_requests_carry_no_extensions(episode_prompt):
    server = _Server(lambda body, n: _reply("<ACTION>done()</ACTION>"))
    try:
        inp = episode_prompt("a sofa", OBJECTS, ROOMS)
        frame = np.zeros((8, 10, 3), np.uint8)
        frame[..., 0] = 255  # pure red in RGB
        inp = type(inp)(**{**inp.__dict__, "image_rgb": frame})
        result = _backend(server.url).decide(inp)
        assert result.action == "done" and (result.prompt_tokens, result.generated_tokens) == (11, 5)
        (body,) = server.bodies
        parts = body["messages"][0]["content"]
        url = parts[0]["image_url"]["url"]
        assert url.startswith("data:image/png;base64,") and parts[1]["text"] == inp.text
        decoded = cv2.imdecode(np.frombuffer(base64.b64decode(url.split(",")[1]), np.uint8), cv2.IMREAD_COLOR)
        assert decoded.shape == (8, 10, 3) and tuple(decoded[0, 0]) == (0, 0, 255)  # BGR red
        assert not {"grammar", "top_k", "min_p", "repeat_penalty"} & set(body)
    finally:
        server.close()


def test_the_api_key_comes_from_the_named_environment_variable(monkeypatch, episode_prompt):
    server = _Server(lambda body, n: _reply("<ACTION>done()</ACTION>"), api_key="s3cret")
    try:
        monkeypatch.setenv("LOCALNAV_TEST_KEY", "s3cret")
        assert _backend(server.url, api_key_env="LOCALNAV_TEST_KEY").decide(
            episode_prompt("a sofa", OBJECTS, ROOMS)).valid
        monkeypatch.setenv("LOCALNAV_TEST_KEY", "wrong")
        with pytest.raises(DeciderError, match="answered HTTP 401"):
            _backend(server.url, api_key_env="LOCALNAV_TEST_KEY").decide(episode_prompt("a sofa", OBJECTS, ROOMS))
        assert len(server.bodies) == 2  # a 401 is not retried
    finally:
        server.close()


def test_an_unset_api_key_variable_fails_at_start_up(monkeypatch):
    monkeypatch.delenv("LOCALNAV_MISSING_KEY", raising=False)
    with pytest.raises(DeciderError, match="LOCALNAV_MISSING_KEY .* is unset"):
        _backend("http://127.0.0.1:9/v1", api_key_env="LOCALNAV_MISSING_KEY")


def test_server_errors_are_retried_with_backoff_up_to_the_bound(episode_prompt):
    server = _Server(lambda body, n: (503, {"error": "busy"}) if n <= 2 else _reply("<ACTION>done()</ACTION>"))
    try:
        assert _backend(server.url, max_retries=2).decide(episode_prompt("a", OBJECTS, ROOMS)).valid
        assert len(server.bodies) == 3
        with pytest.raises(DeciderError, match="failed 2 times, last with HTTP 503"):
            server.bodies.clear()
            _backend(server.url, max_retries=1).decide(episode_prompt("a", OBJECTS, ROOMS))
    finally:
        server.close()


def test_a_slow_server_times_out_with_a_clear_error(episode_prompt):
    server = _Server(lambda body, n: (time.sleep(1.0), _reply("late"))[1])
    try:
        with pytest.raises(DeciderError, match="failed 1 times, last with TimeoutError"):
            _backend(server.url, timeout_s=0.2, max_retries=0).decide(episode_prompt("a", OBJECTS, ROOMS))
    finally:
        server.close()


@pytest.fixture
def chat():
    """Starts scripted chat servers (tests/faults/chat_server.py) on loopback; closes them after."""
    started = []

    def start(script):
        started.append(ChatServer(script))
        started[-1].start()
        return started[-1]

    yield start
    for server in started:
        server.close()


def _refusal(backend, inp) -> str:
    """The DeciderError message `backend` answers `inp` with, which must be one line."""
    with pytest.raises(DeciderError) as refused:
        backend.decide(inp)
    message = str(refused.value)
    assert "\n" not in message, message
    return message


_ENDPOINT = "; check that base_url is an OpenAI-compatible /v1 endpoint$"
_NO_CONTENT = r"answered without choices\[0\]\.message\.content: "
_WITH_CONTENT = {"choices": [{"message": {"role": "assistant", "content": "<ACTION>done()</ACTION>"}}]}
MALFORMED = {
    "a JSON list": (Reply.of_json([]), _NO_CONTENT + r"\[\]"),
    "no choices": (Reply.of_json({"id": "x"}), _NO_CONTENT + r"\{'id': 'x'\}"),
    "empty choices": (Reply.of_json({"choices": []}), _NO_CONTENT + r"\{'choices': \[\]\}"),
    "choices a string": (Reply.of_json({"choices": "done()"}), _NO_CONTENT + r"\{'choices': 'done\(\)'\}"),
    "a null message": (Reply.of_json({"choices": [{"message": None}]}), _NO_CONTENT),
    "numeric content": (Reply.of_json({"choices": [{"message": {"content": 5}}]}),
                        r"choices\[0\]\.message\.content = 5 \(int\), not a string"),
    "content parts": (Reply.of_json({"choices": [{"message": {"content": [{"type": "text", "text": "x"}]}}]}),
                      r"content = \[\{'type': 'text', 'text': 'x'\}\] \(list\), not a string"),
    "usage a string": (Reply.of_json({**_WITH_CONTENT, "usage": "n/a"}), r"usage = 'n/a', not an object"),
    "a NaN token count": (Reply(200, json.dumps({**_WITH_CONTENT, "usage": {"prompt_tokens": float("nan")}}).encode()),
                          r"usage\.prompt_tokens = nan, not a finite number"),
    "a string timing": (Reply.of_json({**_WITH_CONTENT, "timings": {"predicted_ms": "12"}}),
                        r"timings\.predicted_ms = '12', not a finite number"),
    "an HTML body": (Reply(200, b"<html>\n<h1>Bad Gateway</h1>\n</html>"),
                     r"a body that is not JSON \(JSONDecodeError\), starting b'<html>\\n<h1>Bad Gateway"),
    "an empty body": (Reply(200), r"a body that is not JSON \(JSONDecodeError\), starting b''"),
    "a body not in UTF-8": (Reply(200, b"\x80\x81"), r"a body that is not JSON \(UnicodeDecodeError\)"),
}


@pytest.mark.parametrize(("reply", "problem"), MALFORMED.values(), ids=MALFORMED.keys())
def test_a_malformed_reply_is_a_one_line_decider_error(chat, episode_prompt, reply, problem):
    server = chat([reply])
    message = _refusal(_backend(server.url), episode_prompt("a", OBJECTS, ROOMS))
    assert message.startswith(f"{server.url}/chat/completions answered "), message
    assert re.search(problem, message) and re.search(_ENDPOINT, message), message


@pytest.mark.parametrize("status", [300, 400, 401, 404, 418, 451, 500, 501, 503, 599])
def test_an_http_error_of_any_status_is_a_one_line_decider_error(chat, episode_prompt, status):
    server = chat([Reply(status, b"<html>\n<body>no chat here</body>\n</html>\n")])
    message = _refusal(_backend(server.url, max_retries=0), episode_prompt("a", OBJECTS, ROOMS))
    retried = status in (500, 503)
    assert (f"failed 1 times, last with HTTP {status}: " if retried else f"answered HTTP {status}: ") in message
    assert "<html> <body>no chat here</body> </html>" in message, message


@pytest.mark.parametrize(("wire", "failure"), [
    (b"SSH-2.0-OpenSSH_9.6\r\n", "last with BadStatusLine: SSH-2.0-OpenSSH_9.6; check that the server runs"),
    (b"HTTP/1.1 200 OK\r\nContent-Length: 500\r\n\r\n{\"choices\"", "last with IncompleteRead: "),
], ids=["not HTTP", "a body cut short"])
def test_broken_http_is_retried_then_a_decider_error(chat, episode_prompt, wire, failure):
    server = chat([wire, wire])
    message = _refusal(_backend(server.url, max_retries=1), episode_prompt("a", OBJECTS, ROOMS))
    assert f"failed 2 times, {failure}" in message and len(server.requests) == 2


@pytest.mark.parametrize("status", [301, 302, 303, 307, 308])
def test_a_redirect_to_another_port_is_refused_and_the_api_key_never_goes_there(
    chat, monkeypatch, episode_prompt, status
):
    elsewhere = chat([])
    location = elsewhere.url + "/chat/completions"
    server = chat([Reply(status, headers=(("Location", location),))])
    monkeypatch.setenv("LOCALNAV_TEST_KEY", "s3cret")
    backend = _backend(server.url, api_key_env="LOCALNAV_TEST_KEY", max_retries=0)
    message = _refusal(backend, episode_prompt("a", OBJECTS, ROOMS))
    assert message.startswith(f"{server.url}/chat/completions redirected (HTTP {status}) to {location!r}; "
                              "set base_url to the final endpoint"), message
    assert server.requests[0][1]["Authorization"] == "Bearer s3cret"
    assert elsewhere.requests == [], "the redirect was followed (and the API key sent along)"


def test_nobody_listening_is_retried_then_reported(episode_prompt):
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    with pytest.raises(DeciderError, match="failed 2 times, last with URLError"):
        _backend(f"http://127.0.0.1:{port}/v1", max_retries=1).decide(episode_prompt("a", OBJECTS, ROOMS))


_SERVER_EXTRAS = ("fastapi", "uvicorn", "sse_starlette", "pydantic_settings", "starlette_context")


@pytest.mark.slow
@pytest.mark.skipif(
    any(importlib.util.find_spec(name) is None for name in _SERVER_EXTRAS),
    reason="llama-cpp-python's server extras are not installed "
    "(pip install 'llama-cpp-python[server]'); the stdlib server tests cover the client",
)
def test_llama_cpp_pythons_own_server_answers_with_the_grammar(smollm_path, tmp_path, episode_prompt):
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    launcher = (
        "import runpy\nfrom localnav_ros.decider.llama_loading import model_params_patch\n"
        "with model_params_patch(False):\n    runpy.run_module('llama_cpp.server', run_name='__main__')\n"
    )
    process = subprocess.Popen(
        [sys.executable, "-c", launcher, "--model", str(smollm_path), "--host", "127.0.0.1",
         "--port", str(port), "--n_ctx", "1024"],
        stdout=subprocess.DEVNULL, stderr=(tmp_path / "server.log").open("w"),
    )
    try:
        url = f"http://127.0.0.1:{port}/v1"
        for _ in range(120):
            try:
                urllib.request.urlopen(url + "/models", timeout=1).read()
                break
            except OSError:
                assert process.poll() is None, (tmp_path / "server.log").read_text()[-2000:]
                time.sleep(0.5)
        result = _backend(url, llama_cpp_extensions=True).decide(episode_prompt("a sofa", OBJECTS, ROOMS))
        assert result.valid, (result.raw_text, result.invalid_reason)
    finally:
        process.terminate()
        process.wait(timeout=30)
