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


def test_a_reply_without_content_is_a_clear_error(episode_prompt):
    server = _Server(lambda body, n: (200, {"choices": []}))
    try:
        with pytest.raises(DeciderError, match="without choices"):
            _backend(server.url).decide(episode_prompt("a", OBJECTS, ROOMS))
    finally:
        server.close()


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
