# `make demo` and `make test` each set up .venv on a fresh machine, then run.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup browser demo test bench objects clean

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

# The browser tests (tests/test_browser.py) screenshot Meshcat in Debian's headless
# chromium; CI runs as root on a fresh machine, so install it there.
browser:
	@if [ -x /usr/bin/chromium ]; then :; \
	elif command -v apt-get >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
		apt-get update && apt-get install -y chromium; \
	else \
		echo "make: the browser tests need Debian's chromium at /usr/bin/chromium, and apt-get" >&2; \
		echo "  (as root) is not available to install it here: run 'sudo apt-get install -y chromium'." >&2; \
		exit 1; \
	fi

test: setup browser
	$(PY) -m pytest -q

bench: setup
	$(PY) benchmarks/bench_station.py --json

objects: setup
	$(PY) -m drake_tactile.objects --write models/objects

clean:
	rm -rf $(VENV) out
