# maglevsim: `make demo` and `make test` do all the set-up on a fresh machine.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
PIP    := $(VENV)/bin/pip
OUT    ?= out
# numba's compile cache: maglevsim's user cache directory (~/.cache/maglevsim/numba), the same
# for `make demo`, `make test` and a plain `maglevsim` call; MAGLEVSIM_CACHE_DIR moves it

.PHONY: demo test test-slow test-generic test-browser bench lint clean venv
# extra pytest arguments, e.g. `make test PYTEST_ARGS=--durations=15` (what CI does)
PYTEST_ARGS ?=

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip
	$(PIP) install --quiet -e '.[test]'
	touch $@

venv: $(VENV)/.installed

demo: $(VENV)/.installed
	$(VENV)/bin/maglevsim run --out $(OUT)
	@echo "results and plots written to $(OUT)/"

# pytest-xdist spreads the tests over the cores (-n auto); on a cold numba cache the controller
# compiles the kernels once before the workers start (tests/warm_kernels.py)
test: $(VENV)/.installed
	$(PY) -m pytest -m "not slow" -q -n auto $(PYTEST_ARGS)

test-slow: $(VENV)/.installed
	$(PY) -m pytest -m slow -q -n auto $(PYTEST_ARGS)

# the golden and result-file tests on a second code path: numba compiling for a generic CPU and
# numpy's run-time SIMD dispatch switched off (every dispatch target this numpy has), with a
# cache directory of their own; the pinned values hold at their stated tolerance
test-generic: $(VENV)/.installed
	cache=$$(mktemp -d) && trap 'rm -rf "$$cache"' EXIT && \
	NUMBA_CPU_NAME=generic MAGLEVSIM_CACHE_DIR="$$cache" \
	NPY_DISABLE_CPU_FEATURES="$$($(PY) -c 'from numpy._core import _multiarray_umath as m; print(" ".join(m.__cpu_dispatch__))')" \
	$(PY) -m pytest -q -p no:cacheprovider $(PYTEST_ARGS) tests/test_golden.py tests/test_io.py

# report.html in a headless browser: Debian's chromium + chromedriver (apt-get, as root) and
# selenium (the `browser` extra); the normal suite skips the test without them
test-browser: $(VENV)/.installed
	command -v chromium >/dev/null && command -v chromedriver >/dev/null || \
		(apt-get update && apt-get install -y chromium chromium-driver)
	$(PIP) install --quiet -e '.[test,browser]'
	$(PY) -m pytest -m browser -q -rs tests/test_report_browser.py

bench: $(VENV)/.installed
	$(PY) bench/core.py

lint: $(VENV)/.installed
	$(VENV)/bin/ruff check src tests bench

.PHONY: typecheck
typecheck: $(VENV)/.installed
	$(PY) -m mypy src

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache
