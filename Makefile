# Two commands on a fresh machine: `make demo` and `make test`.
# Both create .venv when missing and install everything from pyproject.toml.
PYTHON ?= $(shell command -v python3.11 2>/dev/null || command -v python3)
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test
# Every install, build isolation included, takes the exact versions in constraints.txt.
export PIP_CONSTRAINT := $(CURDIR)/constraints.txt

.PHONY: demo test bench install clean lock

# The service and its commands (make demo); the test tools on top of them (make test).
$(STAMP): pyproject.toml constraints.txt
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e .
	@touch $(STAMP)

$(TEST_STAMP): $(STAMP)
	$(PY) -m pip install --quiet -e '.[test]'
	@touch $(TEST_STAMP)

# constraints.txt anew from the newest versions pyproject.toml allows (then run make test).
lock:
	@rm -rf .lock-venv && $(PYTHON) -m venv .lock-venv
	PIP_CONSTRAINT= .lock-venv/bin/python -m pip install --quiet --upgrade pip setuptools wheel
	PIP_CONSTRAINT= .lock-venv/bin/python -m pip install --quiet '.[test]'
	@{ sed -n '1,2p' constraints.txt; \
	   .lock-venv/bin/python -m pip freeze --all --exclude uvpilot | sort -f; } > constraints.txt.new
	@mv constraints.txt.new constraints.txt && rm -rf .lock-venv build *.egg-info
	@echo "constraints.txt: $$(grep -vc '^#' constraints.txt) exact versions"

# The compiled USV kernels go into the user cache now, so the first run does not compile them.
install: $(STAMP)
	$(PY) -c "from uvpilot.kernels.warm import warm_kernels; warm_kernels()"

demo: $(STAMP)
	$(VENV)/bin/uvpilot demo

# pytest exits 5 when it collected no test: that is our failure, not a pass. The tests run on one
# pytest-xdist worker per core (TEST_WORKERS=0 runs them in this process), each test file on one worker.
TEST_WORKERS ?= auto
test: $(TEST_STAMP)
	@$(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "make test: pytest collected no tests" >&2; exit 1; fi; \
	exit $$rc

bench: $(STAMP)
	$(PY) benchmarks/bench_gnc.py
	$(PY) benchmarks/bench_daemon.py
	$(PY) benchmarks/bench_quad.py
	$(PY) benchmarks/bench_kernels.py
	$(PY) benchmarks/bench_fleet.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache
