# dynfx: every target installs what it needs. `make demo` = set up + run the main job;
# `make test` = set up + run the tests. DYNFX_FULL=1 runs soak/crash/fuzz/bench at full size.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
SUDO   := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
SYSPKGS := tshark libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri libgles2 libopengl0 iproute2
OUT    ?= out/exercise

.PHONY: setup sysdeps venv demo test test-full bench lint typecheck clean

setup: sysdeps $(VENV)/.installed

sysdeps:
	@missing=""; for p in $(SYSPKGS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  $(SUDO) apt-get update -qq && \
	  echo "wireshark-common wireshark-common/install-setuid boolean false" | $(SUDO) debconf-set-selections && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq $$missing >/dev/null; \
	fi

$(VENV)/.installed: pyproject.toml
	@command -v $(PYTHON) >/dev/null || { echo "need $(PYTHON) (Python 3.11 or newer)"; exit 2; }
	@$(PYTHON) -c 'import ensurepip' 2>/dev/null || { \
	  echo "installing Debian's venv support for $(PYTHON)"; \
	  $(SUDO) apt-get update -qq && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq \
	    "$$(basename $(PYTHON))-venv" >/dev/null || DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq python3-venv >/dev/null; }
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	touch $@

demo: setup
	$(VENV)/bin/dynfx exercise --offscreen --out $(OUT)

test: setup
	$(PY) -m pytest -q -n 2 --dist loadfile

test-full: setup
	DYNFX_FULL=1 $(PY) -m pytest -q -n 2 --dist loadfile

bench: setup
	@for b in bench/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

lint: setup
	$(VENV)/bin/ruff check src tests bench
	$(VENV)/bin/ruff format --check src tests bench

typecheck: setup
	$(VENV)/bin/mypy --strict src/dynfx

clean:
	rm -rf $(VENV) out .pytest_cache
