"""The llama_cpp parameters that place the model (GPU layers, flash attention, threads) reach llama.cpp.

`llama_cpp.Llama` is wrapped by a recorder that keeps the keyword arguments and then loads the
real embedded SmolLM2-135M on this CPU-only build, so the whole of load_llama runs; whether a GPU
is there is faked through `llama_supports_gpu_offload` and the system info the log line reads.
"""

import logging

import pytest

from localnav_ros.decider import DeciderConfig, DeciderError, LlamaCppConfig
from localnav_ros.decider.llama_loading import load_llama
from localnav_ros.runtime.parameters import declare_config

llama_cpp = pytest.importorskip("llama_cpp", reason="llama-cpp-python is not installed")

SMOLLM_LAYERS = 30 + 1  # llama.cpp counts the output layer as one more
CUDA_SYSTEM_INFO = b"CUDA : ARCHS = 870 | USE_GRAPHS = 1 | CPU : NEON = 1 | ARM_FMA = 1 | "


@pytest.fixture
def llama_calls(monkeypatch: pytest.MonkeyPatch) -> list[dict[str, object]]:
    """The keyword arguments of every `llama_cpp.Llama(...)` made while the test runs."""
    calls: list[dict[str, object]] = []
    real_llama = llama_cpp.Llama

    def recording(**kwargs: object) -> object:
        calls.append(kwargs)
        return real_llama(**kwargs)

    monkeypatch.setattr(llama_cpp, "Llama", recording)
    return calls


def fake_gpu(monkeypatch: pytest.MonkeyPatch, offload: bool, system_info: bytes = CUDA_SYSTEM_INFO) -> None:
    """Make load_llama see a build that can (or cannot) offload, with `system_info` as its backends."""
    monkeypatch.setattr(llama_cpp, "llama_supports_gpu_offload", lambda: offload)
    monkeypatch.setattr(llama_cpp, "llama_print_system_info", lambda: system_info)


def _load(**options: object) -> None:
    load_llama(LlamaCppConfig(n_ctx=256, **options)).close()


def test_gpu_layers_flash_attention_and_threads_reach_llama(monkeypatch, llama_calls):
    fake_gpu(monkeypatch, offload=True)
    _load(n_gpu_layers=12, flash_attn=True, n_threads=2, n_batch=64)
    (call,) = llama_calls
    assert (call["n_gpu_layers"], call["flash_attn"], call["n_threads"], call["n_threads_batch"], call["n_batch"]) \
        == (12, True, 2, 2, 64)


@pytest.mark.parametrize("offload, expected", [(True, -1), (False, 0)])
def test_the_default_offloads_every_layer_where_a_gpu_can_take_them_and_none_elsewhere(
    monkeypatch, llama_calls, offload, expected
):
    fake_gpu(monkeypatch, offload=offload)
    _load()
    assert llama_calls[0]["n_gpu_layers"] == expected
    assert llama_calls[0]["flash_attn"] is False


def test_a_cpu_only_build_gets_no_gpu_layers_even_when_asked(monkeypatch, llama_calls):
    fake_gpu(monkeypatch, offload=False, system_info=b"CPU : AVX2 = 1 | ")
    _load(n_gpu_layers=20)
    assert llama_calls[0]["n_gpu_layers"] == 0


@pytest.mark.parametrize("offload, system_info, n_gpu_layers, expected", [
    (True, CUDA_SYSTEM_INFO, -1,
     f"backend CUDA, {SMOLLM_LAYERS} of {SMOLLM_LAYERS} layers on the GPU, flash attention on"),
    (True, CUDA_SYSTEM_INFO, 10, f"backend CUDA, 10 of {SMOLLM_LAYERS} layers on the GPU"),
    (False, CUDA_SYSTEM_INFO, -1,
     f"CUDA built in, but no GPU visible: is the NVIDIA runtime on?), 0 of {SMOLLM_LAYERS}"),
    (False, b"CPU : AVX2 = 1 | ", -1,
     f"backend CPU (no GPU backend built in), 0 of {SMOLLM_LAYERS} layers on the GPU"),
])
def test_the_start_up_log_says_which_backend_runs_and_how_many_layers_are_on_the_gpu(
    monkeypatch, caplog, llama_calls, offload, system_info, n_gpu_layers, expected
):
    fake_gpu(monkeypatch, offload=offload, system_info=system_info)
    caplog.set_level(logging.INFO, logger="localnav_ros.decider.llama_loading")
    _load(n_gpu_layers=n_gpu_layers, flash_attn=True)
    (loaded,) = [r.getMessage() for r in caplog.records if r.getMessage().startswith("loaded ")]
    assert expected in loaded


def test_the_real_build_here_reports_where_it_runs(caplog):
    caplog.set_level(logging.INFO, logger="localnav_ros.decider.llama_loading")
    _load()
    (loaded,) = [r.getMessage() for r in caplog.records if r.getMessage().startswith("loaded ")]
    on_gpu = SMOLLM_LAYERS if llama_cpp.llama_supports_gpu_offload() else 0
    assert f"{on_gpu} of {SMOLLM_LAYERS} layers on the GPU, flash attention off" in loaded


def test_a_gpu_layer_count_below_minus_one_is_refused():
    with pytest.raises(DeciderError, match=r"llama_cpp.n_gpu_layers=-2 is out of range: set it at least -1"):
        LlamaCppConfig(n_gpu_layers=-2)


def test_they_are_ros_parameters_of_the_decider_node():
    declared: dict[str, object] = {}
    values = {"llama_cpp.n_gpu_layers": 0, "llama_cpp.flash_attn": True, "llama_cpp.n_threads": 4}

    def declare(name: str, default: object) -> object:
        declared[name] = default
        return values.get(name, default)

    config = declare_config(declare, DeciderConfig)
    assert {name: declared[name] for name in values} == \
        {"llama_cpp.n_gpu_layers": -1, "llama_cpp.flash_attn": False, "llama_cpp.n_threads": 0}
    assert (config.llama_cpp.n_gpu_layers, config.llama_cpp.flash_attn, config.llama_cpp.n_threads) == (0, True, 4)
