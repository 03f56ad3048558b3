# symbolctl: `make demo` and `make test` are all a newcomer needs.
# Both install exact versions from uv.lock (hashes included); pyproject.toml keeps compatible ranges for users who
# `pip install` symbolctl into their own environment.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
UV := $(VENV)/bin/uv
STAMP := $(VENV)/.installed
LATEST := .venv-latest

.PHONY: install test lint demo bench bench-quick lock repin test-latest clean

install: $(STAMP)

# uv itself is the one package pip installs, from requirements-bootstrap.txt (pinned, hashed); uv then installs
# the lock. --locked: refuse a uv.lock that no longer matches pyproject.toml instead of re-resolving it.
# --inexact: keep pip and uv, which the lock does not list.
$(UV):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --require-hashes -r requirements-bootstrap.txt

$(STAMP): pyproject.toml uv.lock | $(UV)
	$(UV) sync --quiet --locked --extra dev --inexact --python $(PY)
	touch $(STAMP)

# --dist loadscope: a module's tests on one worker, so its expensive fixtures (the recorded demonstrations,
# the physics replays) are made once, not once per worker (measured: 165 s against 213 s for the suite)
test: $(STAMP)
	$(PY) -m pytest -n auto --dist loadscope
	$(PY) -m ruff check symbolctl tests bench demos

lint: $(STAMP)
	$(PY) -m ruff check symbolctl tests bench demos

demo: $(STAMP)
	$(PY) demos/machine_tending/run_demo.py
	$(PY) demos/kitting/run_demo.py
	$(PY) demos/stacking/run_demo.py
	$(PY) demos/summary.py

bench: $(STAMP)
	$(PY) bench/run.py

bench-quick: $(STAMP)
	$(PY) bench/run.py --quick

# Upgrade: every dependency to its newest release within pyproject.toml's ranges, then the environment to it.
# Afterwards run `make repin` and `make test`, and check `git diff domains/` (see docs/upgrading.md).
lock: | $(UV)
	$(UV) lock --upgrade
	$(MAKE) install

# The sha256 of the recorded demonstrations (tests/data/taught_demos.json), recorded again in this environment,
# with the versions of the libraries that make those bytes.
repin: $(STAMP)
	$(PY) tests/taught_demos.py --write

# What an upgrade would break, before it is taken: the suite in a separate environment of the newest releases
# (not the lock). Not part of .ci/run.
test-latest: | $(UV)
	$(UV) venv --quiet --allow-existing --python $(PY) $(LATEST)
	$(UV) pip install --quiet --upgrade --python $(LATEST)/bin/python -e '.[dev]'
	$(LATEST)/bin/python -m pytest -n auto --dist loadscope

clean:
	rm -rf $(VENV) $(LATEST) build *.egg-info
