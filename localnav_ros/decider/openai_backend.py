"""A decider behind any OpenAI-compatible /v1/chat/completions endpoint, over urllib.

Serves a cloud model for teacher traces and llama.cpp's own server on the Jetson. The API
key is read from the environment variable the config names (never from a file or a
parameter value, so it stays out of bags and logs). Timeouts, connection errors, broken
HTTP, 429 and 5xx are retried with exponential backoff a bounded number of times; other HTTP
errors fail at once, with the server's message. Redirects are refused, not followed: urllib
would re-send the Authorization header to whatever host the Location names and turn the POST
into a bodyless GET, so the error names the Location to put in base_url instead. Whatever
the server answers, the failure is a one-line DeciderError, never another exception, so the
navigator's fallback runs and the node lives on. Without server timings,
generation_seconds is the round trip, retries included.
"""

from __future__ import annotations

import http.client
import json
import logging
import math
import os
import time
import urllib.error
import urllib.request
from typing import Any

from localnav_ros.decider.chat import build_messages
from localnav_ros.decider.config import OpenAIConfig, SamplingConfig
from localnav_ros.decider.errors import DeciderError
from localnav_ros.decider.grammar import ResponseFormat, grammar_for
from localnav_ros.decider.types import DecisionInput, DecisionResult, result_from_text

__all__ = ["OpenAIBackend"]

logger = logging.getLogger(__name__)

BACKEND_NAME = "openai"
_RETRIED_STATUS = frozenset({408, 429, 500, 502, 503, 504})
_EXCERPT_CHARS = 200
_CHECK_ENDPOINT = "check that base_url is an OpenAI-compatible /v1 endpoint"


def _excerpt(value: Any) -> str:
    """`value` for a one-line message: repr (newlines escaped), cut to _EXCERPT_CHARS."""
    text = repr(value)
    return text if len(text) <= _EXCERPT_CHARS else text[:_EXCERPT_CHARS] + "..."


def _error_body(error: urllib.error.HTTPError) -> str:
    """The server's message in an HTTP error, on one line; the body itself may fail to arrive."""
    try:
        body = error.read().decode("utf-8", errors="replace")
    except (OSError, http.client.HTTPException) as failure:
        body = f"(body unreadable: {type(failure).__name__})"
    return " ".join(body.split())[:300]


class _RefuseRedirects(urllib.request.HTTPRedirectHandler):
    """Makes every redirect an HTTPError (the 3xx itself) instead of following it.

    Following would copy the Authorization header to the Location's host and port.
    """

    def redirect_request(self, *args: Any) -> None:
        return None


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
        self._opener = urllib.request.build_opener(_RefuseRedirects)

    def request_body(self, inp: DecisionInput) -> dict[str, Any]:
        """The JSON body sent for `inp`."""
        grammar = grammar_for(inp, self._response)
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

    def _post_once(self, payload: bytes) -> bytes:
        headers = {"Content-Type": "application/json"}
        if self._api_key:
            headers["Authorization"] = f"Bearer {self._api_key}"
        request = urllib.request.Request(self._url, data=payload, headers=headers, method="POST")
        with self._opener.open(request, timeout=self._config.timeout_s) as answer:
            return answer.read()

    def _refusal(self, error: urllib.error.HTTPError) -> DeciderError:
        """The error for an HTTP status that a retry will not change."""
        location = error.headers.get("Location") if error.headers else None
        if 300 <= error.code < 400 and location:
            return DeciderError(
                f"{self._url} redirected (HTTP {error.code}) to {location!r}; set base_url to the "
                "final endpoint (redirects are not followed, so the API key never leaves the "
                "configured host)"
            )
        return DeciderError(
            f"{self._url} answered HTTP {error.code}: {_error_body(error)}; check the model "
            "name, the API key and llama_cpp_extensions"
        )

    def _fetch(self, payload: bytes) -> bytes:
        """The body of a 2xx answer, retrying what a retry may cure."""
        attempts = self._config.max_retries + 1
        for attempt in range(attempts):
            try:
                return self._post_once(payload)
            except urllib.error.HTTPError as error:
                if error.code not in _RETRIED_STATUS:
                    raise self._refusal(error) from error
                failure = f"HTTP {error.code}: {_error_body(error)}"
            except (OSError, http.client.HTTPException) as error:  # URLError, timeouts, broken HTTP
                reason = " ".join(str(getattr(error, "reason", error)).split())  # one line
                failure = f"{type(error).__name__}: {reason}"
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

    def _post(self, payload: bytes) -> Any:
        """The answer to `payload`, parsed; not retried: a server that sends junk sends it again."""
        body = self._fetch(payload)
        try:
            return json.loads(body)
        except (ValueError, RecursionError) as error:  # not JSON, not UTF-8, or nested too deep
            raise DeciderError(
                f"{self._url} answered with a body that is not JSON ({type(error).__name__}), "
                f"starting {_excerpt(body[:80])}; {_CHECK_ENDPOINT}"
            ) from error

    def _content(self, reply: Any) -> str:
        """choices[0].message.content; null (a refusal, a tool call) is an empty answer."""
        try:
            content = reply["choices"][0]["message"]["content"]
        except (KeyError, IndexError, TypeError) as error:
            raise DeciderError(
                f"{self._url} answered without choices[0].message.content: {_excerpt(reply)}; "
                f"{_CHECK_ENDPOINT}"
            ) from error
        if content is not None and not isinstance(content, str):
            raise DeciderError(
                f"{self._url} answered with choices[0].message.content = {_excerpt(content)} "
                f"({type(content).__name__}), not a string; {_CHECK_ENDPOINT}"
            )
        return content or ""

    def _statistic(self, reply: dict[str, Any], section: str, field: str, default: float) -> float:
        """reply[section][field] (usage, timings) as a finite number; `default` when absent or null."""
        values = reply.get(section) or {}
        if not isinstance(values, dict):
            raise DeciderError(
                f"{self._url} answered with {section} = {_excerpt(values)}, not an object; {_CHECK_ENDPOINT}"
            )
        value = values.get(field)
        if value is None:
            return default
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise DeciderError(
                f"{self._url} answered with {section}.{field} = {_excerpt(value)}, not a finite "
                f"number; {_CHECK_ENDPOINT}"
            )
        return float(value)

    def decide(self, inp: DecisionInput) -> DecisionResult:
        """Answer one request over HTTP.

        Raises:
            DeciderError: when every attempt failed, the server refused or redirected, or the
                answer is not a chat completion (no JSON, no string content, non-numeric usage).
        """
        started_s = time.monotonic()
        reply = self._post(json.dumps(self.request_body(inp)).encode("utf-8"))
        round_trip_ms = (time.monotonic() - started_s) * 1000.0
        content = self._content(reply)
        # llama.cpp's server reports its own timings; otherwise the round trip is all we know.
        return result_from_text(
            content,
            inp,
            BACKEND_NAME,
            prompt_tokens=int(self._statistic(reply, "usage", "prompt_tokens", 0)),
            generated_tokens=int(self._statistic(reply, "usage", "completion_tokens", 0)),
            prompt_seconds=self._statistic(reply, "timings", "prompt_ms", 0.0) / 1000.0,
            generation_seconds=self._statistic(reply, "timings", "predicted_ms", round_trip_ms) / 1000.0,
            cached_prompt_tokens=int(self._statistic(reply, "timings", "cache_n", 0)),
        )
