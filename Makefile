# LocalNav-ROS: set-up, demo, tests and benchmarks. Each target installs what it needs first.
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.stamp-setup
# Debian libraries the wheels load: libusb for open3d, libgomp for open3d/torch/llama.cpp.
APT_PACKAGES := libusb-1.0-0 libgomp1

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
	# llama-cpp-python builds llama.cpp from source here (about 13 minutes on 2 cores; pip caches the wheel).
	$(PY) -m pip install -q -e ".[training,segmentation,test]"
	touch $(STAMP)

# The main job: the paper's four-target handheld run in the simulator, on the embedded model.
demo: setup
	$(VENV)/bin/localnav run handheld_four_targets --max-queries 12 --out out/demo

test: setup
	$(PY) -m pytest -q

test-fast: setup
	$(PY) -m pytest -q -m "not slow"

bench: setup
	$(PY) scripts/bench_all.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache
