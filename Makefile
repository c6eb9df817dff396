# LocalNav-ROS: set-up, demo, tests and benchmarks. Each target installs what it needs first.
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.stamp-setup
# Debian libraries the wheels load: libusb for open3d, libgomp for open3d/torch/llama.cpp.
APT_PACKAGES := libusb-1.0-0 libgomp1
# llama.cpp is built for one portable instruction set (x86-64-v3: AVX2, FMA, F16C, BMI2; no
# AVX-512, no -march=native, no runtime CPU-variant dispatch), so every x86-64 machine runs the
# same kernels and generates the same tokens as the regression files (bags/README.md). aarch64
# (the Jetson) builds for its own CPU; the regression pass says which tier ran there.
LLAMA_CPP_VERSION := 0.3.38
ifeq ($(shell uname -m),x86_64)
LLAMA_CMAKE_ARGS ?= -DGGML_NATIVE=OFF -DGGML_SSE42=ON -DGGML_AVX=ON -DGGML_AVX2=ON -DGGML_FMA=ON \
  -DGGML_F16C=ON -DGGML_BMI2=ON -DGGML_AVX_VNNI=OFF -DGGML_AVX512=OFF -DGGML_BACKEND_DL=OFF \
  -DGGML_CPU_ALL_VARIANTS=OFF
endif

.PHONY: setup demo test test-fast bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	@if [ "$$(id -u)" = "0" ] && command -v apt-get >/dev/null; then \
	  dpkg -s $(APT_PACKAGES) >/dev/null 2>&1 || { apt-get update -qq && apt-get install -y -qq $(APT_PACKAGES); }; \
	else echo "not root: make sure these Debian packages are installed: $(APT_PACKAGES)"; fi
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip wheel setuptools
	# torch first, pinned, so pip takes the CPU build instead of a multi-GB CUDA one.
	$(PY) -m pip install -q "torch==2.13.0"
	# llama-cpp-python builds llama.cpp from source here (setup took 5 to 8 minutes on 2 cores). No wheel
	# cache: pip keys it by version, not by the build flags above.
	$(PY) -m pip show llama-cpp-python 2>/dev/null | grep -qx "Version: $(LLAMA_CPP_VERSION)" || \
	  CMAKE_ARGS="$(LLAMA_CMAKE_ARGS)" FORCE_CMAKE=1 $(PY) -m pip install -q --no-cache-dir \
	    "llama-cpp-python[server]==$(LLAMA_CPP_VERSION)"
	$(PY) -m pip install -q -e ".[training,segmentation,test,dds,cluster]"
	touch $(STAMP)

# The main job: the paper's four-target handheld run in the simulator, on the embedded model.
demo: setup
	$(VENV)/bin/localnav run handheld_four_targets --max-queries 12 --out out/demo

test: setup
	$(PY) -m pytest -q

test-fast: setup
	$(PY) -m pytest -q -m "not slow"

# Every benchmark (the quick variant where the full one takes over 10 minutes) into
# docs/bench_results.json, then the README's Status table from it.
bench: setup
	$(PY) scripts/bench_all.py
	$(PY) scripts/status_table.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache
