# symbolctl: `make demo` and `make test` are all a newcomer needs.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: install test lint demo bench bench-quick clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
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
	$(PY) demos/summary.py

bench: $(STAMP)
	$(PY) bench/run.py

bench-quick: $(STAMP)
	$(PY) bench/run.py --quick

clean:
	rm -rf $(VENV) build *.egg-info
