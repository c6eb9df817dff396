"""Every file type the command line reads, garbled or cut short, ends in a clean exit and one line.

Bags, model and LoRA GGUFs, parameter YAML and Spark-DSG JSON are drawn as random bytes or as
the real file truncated at a random point; the CLI runs in its own process (a crash inside a C
library would otherwise take the test run with it) and must exit 0, 1 or 2 with no traceback and,
when it fails, end with a line saying why.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from localnav_ros.bags import BagWriter
from localnav_ros.decider.llama_loading import EMBEDDED_ADAPTER_PATH, default_model_path
from localnav_ros.msgs import make

ROOT = Path(__file__).resolve().parents[2]
BAG = next((ROOT / "bags" / "quadruped_person_chair").glob("*.mcap"))
CHECK = settings(max_examples=6, deadline=None, derandomize=True,
                 suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def cli(*args: str | Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "localnav_ros.cli", *map(str, args)], capture_output=True,
                          text=True, timeout=300, cwd=ROOT)


def assert_clean(proc: subprocess.CompletedProcess) -> None:
    assert proc.returncode in (0, 1, 2), (proc.returncode, proc.stderr[-2000:])
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    if proc.returncode:  # the reason is the last line on stderr (after any log or progress lines)
        assert proc.stderr.strip(), "failed without saying why"
        assert len(proc.stderr.strip().splitlines()[-1]) < 2000, proc.stderr[-2000:]


def cut_or_random(real: Path) -> st.SearchStrategy[bytes]:
    """The real file cut at a random point, or random bytes."""
    size = real.stat().st_size
    return st.one_of(
        st.integers(0, size - 1).map(lambda n: real.read_bytes()[:n]),
        st.binary(min_size=0, max_size=4096),
    )


@pytest.fixture(scope="module")
def tiny_bag(tmp_path_factory) -> Path:
    """A one-message bag, so a replay that gets as far as the bag ends at once."""
    path = tmp_path_factory.mktemp("bag") / "tiny.mcap"
    with BagWriter(path) as writer:
        writer.write("/localnav/task", "localnav_msgs/msg/Task", 1_000_000_000,
                     make("localnav_msgs/msg/Task", task_id="t", goal_text="a chair"))
    return path


@pytest.mark.slow
@CHECK
@given(data=cut_or_random(BAG))
def test_a_garbled_bag_gives_a_clean_exit(tmp_path, data):
    path = tmp_path / "garbled.mcap"
    path.write_bytes(data)
    assert_clean(cli("bag", "info", path))


@pytest.mark.slow
@CHECK
@given(data=st.one_of(st.binary(max_size=512), st.text(max_size=512).map(str.encode)))
def test_a_garbled_parameter_file_gives_a_clean_exit(tmp_path, tiny_bag, data):
    path = tmp_path / "garbled.yaml"
    path.write_bytes(data)
    assert_clean(cli("replay", tiny_bag, "--nodes", "navigator", "--config", path, "--out", tmp_path / "out"))


@pytest.mark.slow
@CHECK
@given(data=cut_or_random(EMBEDDED_ADAPTER_PATH))
def test_a_garbled_lora_adapter_gives_a_clean_exit(tmp_path, tiny_bag, data):
    adapter = tmp_path / "adapter.gguf"
    adapter.write_bytes(data)
    params = tmp_path / "params.yaml"
    params.write_text(f"vlm_decider:\n  ros__parameters:\n    llama_cpp:\n      lora_path: {adapter}\n")
    assert_clean(cli("replay", tiny_bag, "--nodes", "vlm_decider", "--decider", "llama_cpp", "--config", params,
                     "--out", tmp_path / "out"))


@pytest.mark.slow
@CHECK
@given(data=cut_or_random(default_model_path()))
def test_a_garbled_model_gives_a_clean_exit(tmp_path, tiny_bag, data):
    model = tmp_path / "model.gguf"
    model.write_bytes(data)
    params = tmp_path / "params.yaml"
    params.write_text(f"vlm_decider:\n  ros__parameters:\n    llama_cpp:\n      model_path: {model}\n"
                      "      lora_path: ''\n")
    assert_clean(cli("replay", tiny_bag, "--nodes", "vlm_decider", "--decider", "llama_cpp", "--config", params,
                     "--out", tmp_path / "out"))


@pytest.mark.slow
@CHECK
@given(data=st.data())
def test_a_garbled_scene_graph_gives_a_clean_exit(tmp_path, realdata, data):
    graph = realdata / "spark_dsg" / "apartment_dsg.json"
    path = tmp_path / "garbled.json"
    path.write_bytes(data.draw(cut_or_random(graph)))
    assert_clean(cli("prompt", "--dsg", path, "--goal", "a lamp"))
