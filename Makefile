# `make demo` and `make test` each set up .venv on a fresh machine, then run.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup demo test bench objects clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade pip
	# The CPU build of torch from this machine's disk, before the package (an
	# unpinned torch would pull a multi-GB CUDA build).
	$(PY) -m pip install torch==2.13.0
	$(PY) -m pip install -e '.[test]'
	touch $(STAMP)

setup: $(STAMP)

demo: setup
	$(VENV)/bin/drake-tactile demo --html out/demo.html

test: setup
	$(PY) -m pytest -q

bench: setup
	$(PY) benchmarks/bench_station.py --json

objects: setup
	$(PY) -m drake_tactile.objects --write models/objects

clean:
	rm -rf $(VENV) out
