# `make demo` and `make test` each set up .venv on a fresh machine, then run.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
TORCH := torch==2.13.0
TORCH_INDEX ?= https://download.pytorch.org/whl/cpu

.PHONY: setup browser lint demo picture test bench objects clean

# torch's CPU build is installed first: the default torch wheel for Linux is the CUDA
# build, which pulls about 3 GB of NVIDIA libraries. PyTorch's CPU wheel index (TORCH_INDEX)
# is added as an extra index; its `+cpu` build sorts above the plain version, so pip takes
# it wherever that index is reachable. Where it is not (an offline machine), pip goes on
# with its configured indexes and wheel folders alone. The package's install then keeps
# the torch already there.
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade pip
	$(PY) -m pip install --timeout 20 --retries 1 --extra-index-url $(TORCH_INDEX) $(TORCH) \
		|| { echo "make: $(TORCH_INDEX) could not be used; installing $(TORCH) from pip's configured indexes" >&2; \
		     $(PY) -m pip install $(TORCH); }
	$(PY) -m pip install -e '.[test]'
	touch $(STAMP)

setup: $(STAMP)

demo: setup
	$(VENV)/bin/drake-tactile demo --html out/demo.html

# The README's picture: the demo's replay at its last step, in headless chromium.
picture: demo browser
	$(PY) tests/headless_chromium.py out/demo.html docs/img/demo.png --seek 1000 --width 1100 --height 640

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

lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

test: setup browser lint
	$(PY) -m pytest -q

bench: setup
	$(PY) benchmarks/bench_station.py --json

objects: setup
	$(PY) -m drake_tactile.objects --write models/objects

clean:
	rm -rf $(VENV) out
