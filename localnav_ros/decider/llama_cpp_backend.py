"""The in-process llama.cpp decider: grammar-constrained, seeded, reusing the prompt prefix.

Text prompts are rendered with the model's own chat template and evaluated through
`Llama.create_completion` on one long-lived `Llama`, which keeps the KV cache of the longest
common token prefix with the previous call: an episode's prompts share their instructions
and most of the scene graph, so only the changed tail is evaluated again. Image prompts go
through llama.cpp's generic multimodal handler (MTMDChatHandler), which re-evaluates the
whole prompt every time: in llama-cpp-python 0.3.38 its __call__ resets the model and clears
the KV cache before each prompt. A handler that kept the cache would save little here: the
user turn puts the images first (chat.build_messages, as the paper's prompt does) and every
decision brings a new set-of-marks frame, so everything after the chat template's few opening
tokens changes anyway. Token counts and times come from llama.cpp's own perf counters.
A check adapter of its own (check_lora_path) is loaded beside the decisions' and set on the
context for the target checks only.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
from collections.abc import Iterator
from typing import Any

from localnav_ros.decider.chat import build_messages
from localnav_ros.decider.config import LlamaCppConfig, SamplingConfig
from localnav_ros.decider.errors import DeciderError
from localnav_ros.decider.grammar import ResponseFormat, ResponseGrammar, build_grammar, grammar_for
from localnav_ros.decider.llama_loading import load_check_adapter, load_llama
from localnav_ros.decider.types import DecisionInput, DecisionResult, result_from_text

__all__ = ["LlamaCppBackend", "models_kept_loaded"]

logger = logging.getLogger(__name__)

BACKEND_NAME = "llama_cpp"

# Models (and check adapters) loaded inside models_kept_loaded(), by configuration, for the rest of the process.
_KEPT: dict[LlamaCppConfig, tuple[Any, Any]] = {}
_keeping = False


@contextlib.contextmanager
def models_kept_loaded() -> Iterator[None]:
    """Within this block a backend takes the model that an earlier one with the same configuration
    loaded, reset, instead of loading it again; models loaded here stay loaded after it.

    An evaluation worker runs one episode after another, each in a fresh graph: it loads each
    model once, not once an episode. A reset model decides as a freshly loaded one (its KV cache
    is empty and each decision is seeded). Only one backend may hold a model at a time, so the
    block holds one graph.
    """
    global _keeping
    previous, _keeping = _keeping, True
    try:
        yield
    finally:
        _keeping = previous


class LlamaCppBackend:
    """A decider answering with a GGUF model in this process.

    Owns a resettable state (the KV cache); one instance serves one robot and is not
    thread-safe.
    """

    def __init__(
        self, config: LlamaCppConfig, sampling: SamplingConfig, response: ResponseFormat
    ) -> None:
        """Load the model and check its contract (chat template, context size).

        Raises:
            DeciderError: for a missing or corrupt model, or one without a chat template.
        """
        import llama_cpp  # load_llama already raised a clear ImportError if missing

        self._lib = llama_cpp
        self._config = config
        self._sampling = sampling
        self._response = response
        kept = _KEPT.get(config) if _keeping else None
        if kept is None:
            kept = _load(config)
        else:
            kept[0].reset()
        self._llm, self._check_adapter = kept
        self._holds_check_adapter: bool | None = None  # unknown: a kept model may hold either
        template = self._llm.metadata.get("tokenizer.chat_template", "")
        if not template:
            self._llm.close()
            raise DeciderError(
                f"model {self._llm.model_path} has no tokenizer.chat_template; "
                "use an instruct/chat GGUF or one converted with its template"
            )
        if _keeping:
            _KEPT[config] = kept
        self._formatter = llama_cpp.llama_chat_format.Jinja2ChatFormatter(
            template=template,
            eos_token=self._token_text(self._llm.token_eos()),
            bos_token=self._token_text(self._llm.token_bos()),
        )
        self._sees_images = bool(config.mmproj_path)
        smallest = build_grammar([], [], response).max_tokens
        if smallest + 32 > self._llm.n_ctx():
            raise DeciderError(
                f"n_ctx={self._llm.n_ctx()} cannot hold even an empty prompt and a "
                f"{smallest}-token answer; raise n_ctx or lower the reasoning bound"
            )

    def _token_text(self, token: int) -> str:
        return self._llm._model.token_get_text(token) if token >= 0 else ""

    @property
    def model_path(self) -> str:
        """Path of the loaded GGUF."""
        return str(self._llm.model_path)

    def prompt_tokens(self, inp: DecisionInput) -> list[int]:
        """The token sequence a text prompt is evaluated as (chat template applied)."""
        rendered = self._formatter(messages=build_messages(inp, with_images=False))
        return self._llm.tokenize(
            rendered.prompt.encode("utf-8"), add_bos=not rendered.added_special, special=True
        )

    def reset(self) -> None:
        """Forget the KV cache, so the next decision evaluates its prompt in full."""
        self._llm.reset()

    def close(self) -> None:
        """Free the model and its context (not one kept loaded by models_kept_loaded)."""
        if _KEPT.get(self._config, (None,))[0] is not self._llm:
            self._llm.close()

    def _sampling_kwargs(self, inp: DecisionInput, grammar: ResponseGrammar) -> dict[str, Any]:
        kwargs: dict[str, Any] = {
            "max_tokens": grammar.max_tokens,
            "temperature": self._sampling.temperature,
            "top_p": self._sampling.top_p,
            "top_k": self._sampling.top_k,
            "min_p": self._sampling.min_p,
            "repeat_penalty": self._sampling.repeat_penalty,
            "seed": inp.seed,
        }
        if self._response.use_grammar:
            kwargs["grammar"] = self._lib.LlamaGrammar.from_string(grammar.text, verbose=False)
        return kwargs

    def decide(self, inp: DecisionInput) -> DecisionResult:
        """Answer one request.

        Raises:
            DeciderError: when the prompt plus the answer budget exceeds n_ctx.
        """
        grammar = grammar_for(inp, self._response)
        self._select_adapter(inp.check)
        self._lib.llama_perf_context_reset(self._llm.ctx)
        if self._sees_images and inp.images_rgb():
            raw_text, prompt_tokens, generated_tokens = self._decide_with_images(inp, grammar)
            cached = 0
        else:
            raw_text, prompt_tokens, generated_tokens, cached = self._decide_text(inp, grammar)
        perf = self._lib.llama_perf_context(self._llm.ctx)
        return result_from_text(
            raw_text,
            inp,
            BACKEND_NAME,
            prompt_tokens=prompt_tokens,
            generated_tokens=generated_tokens,
            prompt_seconds=perf.t_p_eval_ms / 1000.0,
            generation_seconds=perf.t_eval_ms / 1000.0,
            cached_prompt_tokens=cached,
        )

    def _select_adapter(self, check: bool) -> None:
        """Set the check adapter on the context for a check, the decisions' for a decision.

        The KV cache was computed with the other adapter's weights, so a change empties it.
        """
        if self._check_adapter is None or self._holds_check_adapter is check:
            return
        adapter = self._check_adapter if check else self._llm._lora_adapter
        if adapter is None:  # decisions without an adapter
            adapters, scales, count = None, None, 0
        else:
            adapters = (self._lib.llama_adapter_lora_p_ctypes * 1)(adapter)
            scales, count = (ctypes.c_float * 1)(self._config.lora_scale), 1
        if self._lib.llama_set_adapters_lora(self._llm.ctx, adapters, count, scales):
            raise DeciderError(f"llama.cpp could not set the {'check' if check else 'decision'} LoRA adapter")
        self._llm.reset()
        self._holds_check_adapter = check

    def _check_fits(self, prompt_tokens: int, grammar: ResponseGrammar) -> None:
        if prompt_tokens + grammar.max_tokens > self._llm.n_ctx():
            raise DeciderError(
                f"prompt of {prompt_tokens} tokens plus an answer of up to {grammar.max_tokens} "
                f"exceeds n_ctx={self._llm.n_ctx()}; raise n_ctx or shorten the prompt"
            )

    def _decide_text(self, inp: DecisionInput, grammar: ResponseGrammar) -> tuple[str, int, int, int]:
        tokens = self.prompt_tokens(inp)
        self._check_fits(len(tokens), grammar)
        if not self._config.reuse_prefix:
            self._llm.reset()
        # Mirrors Llama.generate: the common prefix stays, at least one token is re-evaluated.
        common = self._lib.Llama.longest_token_prefix(self._llm._input_ids.tolist(), tokens)
        cached = min(common, len(tokens) - 1)
        completion = self._llm.create_completion(prompt=tokens, **self._sampling_kwargs(inp, grammar))
        usage = completion["usage"]
        return completion["choices"][0]["text"], usage["prompt_tokens"], usage["completion_tokens"], cached

    def _decide_with_images(self, inp: DecisionInput, grammar: ResponseGrammar) -> tuple[str, int, int]:
        try:
            completion = self._llm.create_chat_completion(
                messages=build_messages(inp, with_images=True), **self._sampling_kwargs(inp, grammar)
            )
        except ValueError as error:
            raise DeciderError(
                f"the multimodal prompt failed in llama.cpp ({error}); raise n_ctx or send "
                "smaller images"
            ) from error
        usage = completion["usage"]
        content = completion["choices"][0]["message"]["content"] or ""
        return content, usage["prompt_tokens"], usage["completion_tokens"]


def _load(config: LlamaCppConfig) -> tuple[Any, Any]:
    """The model of `config` and its check adapter (None without one)."""
    llm = load_llama(config)
    try:
        return llm, load_check_adapter(llm, config)
    except DeciderError:
        llm.close()
        raise
