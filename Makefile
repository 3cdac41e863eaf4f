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
CHROMIUM ?= /usr/bin/chromium
APT_GET ?= apt-get
browser:
	@if [ -x $(CHROMIUM) ]; then :; \
	elif command -v $(APT_GET) >/dev/null 2>&1 && [ "$$(id -u)" = 0 ]; then \
		$(APT_GET) update && DEBIAN_FRONTEND=noninteractive $(APT_GET) install -y chromium; \
	else \
		echo "make: the browser tests need Debian's chromium at $(CHROMIUM), and $(APT_GET)" >&2; \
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
