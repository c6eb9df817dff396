"""A decider behind any OpenAI-compatible /v1/chat/completions endpoint, over urllib.

Serves a cloud model for teacher traces and llama.cpp's own server on the Jetson. The API
key is read from the environment variable the config names (never from a file or a
parameter value, so it stays out of bags and logs). Timeouts, connection errors, 429 and
5xx are retried with exponential backoff a bounded number of times; other HTTP errors fail
at once, with the server's message. Without server timings, generation_seconds is the
round trip, retries included.
"""

from __future__ import annotations

import json
import logging
import os
import time
import urllib.error
import urllib.request
from typing import Any

from localnav_ros.decider.config import OpenAIConfig, SamplingConfig
from localnav_ros.decider.errors import DeciderError
from localnav_ros.decider.grammar import ResponseFormat, build_grammar
from localnav_ros.decider.messages import build_messages
from localnav_ros.decider.types import DecisionInput, DecisionResult, result_from_text

__all__ = ["OpenAIBackend"]

logger = logging.getLogger(__name__)

BACKEND_NAME = "openai"
_RETRIED_STATUS = frozenset({408, 429, 500, 502, 503, 504})


class OpenAIBackend:
    """A decider that asks an HTTP chat-completions endpoint."""

    def __init__(
        self, config: OpenAIConfig, sampling: SamplingConfig, response: ResponseFormat
    ) -> None:
        """Check the configuration and read the API key.

        Raises:
            DeciderError: when the named API-key variable is unset or the URL is not HTTP(S).
        """
        if not config.base_url.startswith(("http://", "https://")):
            raise DeciderError(f"base_url {config.base_url!r} is not an http(s) URL")
        self._api_key = ""
        if config.api_key_env:
            self._api_key = os.environ.get(config.api_key_env, "")
            if not self._api_key:
                raise DeciderError(
                    f"environment variable {config.api_key_env} (api_key_env) is unset or "
                    "empty; export the API key there"
                )
        self._config = config
        self._sampling = sampling
        self._response = response
        self._url = config.base_url.rstrip("/") + "/chat/completions"

    def request_body(self, inp: DecisionInput) -> dict[str, Any]:
        """The JSON body sent for `inp`."""
        grammar = build_grammar(inp.valid_object_ids, inp.valid_room_ids, self._response)
        body: dict[str, Any] = {
            "model": self._config.model,
            "messages": build_messages(inp, with_images=True),
            "temperature": self._sampling.temperature,
            "top_p": self._sampling.top_p,
            "max_tokens": grammar.max_tokens,
            "seed": inp.seed,
        }
        if self._config.llama_cpp_extensions:
            body.update(
                top_k=self._sampling.top_k,
                min_p=self._sampling.min_p,
                repeat_penalty=self._sampling.repeat_penalty,
            )
            if self._response.use_grammar:
                body["grammar"] = grammar.text
        return body

    def _post_once(self, payload: bytes) -> dict[str, Any]:
        headers = {"Content-Type": "application/json"}
        if self._api_key:
            headers["Authorization"] = f"Bearer {self._api_key}"
        request = urllib.request.Request(self._url, data=payload, headers=headers, method="POST")
        with urllib.request.urlopen(request, timeout=self._config.timeout_s) as answer:
            return json.loads(answer.read().decode("utf-8"))

    def _post(self, payload: bytes) -> dict[str, Any]:
        attempts = self._config.max_retries + 1
        for attempt in range(attempts):
            try:
                return self._post_once(payload)
            except urllib.error.HTTPError as error:
                detail = error.read().decode("utf-8", errors="replace")[:300]
                if error.code not in _RETRIED_STATUS:
                    raise DeciderError(
                        f"{self._url} answered HTTP {error.code}: {detail}; check the model "
                        "name, the API key and llama_cpp_extensions"
                    ) from error
                failure = f"HTTP {error.code}: {detail}"
            except (urllib.error.URLError, TimeoutError, ConnectionError) as error:
                failure = f"{type(error).__name__}: {getattr(error, 'reason', error)}"
            except json.JSONDecodeError as error:
                raise DeciderError(f"{self._url} answered with invalid JSON: {error}") from error
            if attempt + 1 < attempts:
                delay_s = self._config.backoff_s * 2**attempt
                logger.warning(
                    "decider request to %s failed (%s); retry %d/%d in %.1f s",
                    self._url, failure, attempt + 1, self._config.max_retries, delay_s,
                )
                time.sleep(delay_s)
        raise DeciderError(
            f"{self._url} failed {attempts} times, last with {failure}; check that the server "
            "runs and is reachable, or raise timeout_s / max_retries"
        )

    def decide(self, inp: DecisionInput) -> DecisionResult:
        """Answer one request over HTTP.

        Raises:
            DeciderError: when every attempt failed or the answer has no message content.
        """
        started_s = time.monotonic()
        reply = self._post(json.dumps(self.request_body(inp)).encode("utf-8"))
        round_trip_s = time.monotonic() - started_s
        try:
            content = reply["choices"][0]["message"]["content"] or ""
        except (KeyError, IndexError, TypeError) as error:
            raise DeciderError(
                f"{self._url} answered without choices[0].message.content: {str(reply)[:300]}"
            ) from error
        usage = reply.get("usage") or {}
        # llama.cpp's server reports its own timings; otherwise the round trip is all we know.
        timings = reply.get("timings") or {"predicted_ms": round_trip_s * 1000.0}
        return result_from_text(
            content,
            inp,
            BACKEND_NAME,
            prompt_tokens=int(usage.get("prompt_tokens", 0)),
            generated_tokens=int(usage.get("completion_tokens", 0)),
            prompt_seconds=float(timings.get("prompt_ms", 0.0)) / 1000.0,
            generation_seconds=float(timings.get("predicted_ms", 0.0)) / 1000.0,
            cached_prompt_tokens=int(timings.get("cache_n", 0)),
        )
