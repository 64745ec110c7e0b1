# The two set-up commands of the README: both create or refresh .venv.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.pamleg-installed

.PHONY: reproduce test test-fast lint bench clean chromium

$(STAMP): pyproject.toml Makefile
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,fast]'
	touch $(STAMP)

reproduce: $(STAMP)
	$(BIN)/pamleg reproduce

# The browser tests (tests/server/) drive Debian's chromium; installed when missing
# (apt-get: needs root and the Debian package registry).  apt's errors stay visible.
chromium:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "installing chromium for the browser tests (apt-get) ..." && \
	  apt-get update -q && \
	  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends chromium && \
	  command -v chromium >/dev/null 2>&1 && echo "chromium installed: $$(command -v chromium)"; \
	} || { echo "make: could not install chromium for the browser tests (apt-get needs" \
	  "root and the Debian package registry); install it (apt-get install chromium)" \
	  "and run make test again" >&2; exit 1; }

# Two processes, each test file whole on one (module fixtures run once; no test binds a
# fixed port: servers and Dask clusters take free ones); the ten slowest tests are listed
# at the end.
PYTEST_PARALLEL := -n 2 --dist loadfile --durations=10

test: $(STAMP) chromium
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/python -m pytest $(PYTEST_PARALLEL)

# The inner loop: the whole suite but the slow tests (over about 5 s), the fuzz, the
# browser (no chromium needed) and the Dask clusters.  CI runs make test.
test-fast: $(STAMP)
	$(BIN)/python -m pytest $(PYTEST_PARALLEL) -m "not slow and not fuzz and not browser and not cluster"

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples

bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf $(VENV) pamleg-out
