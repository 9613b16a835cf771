# Set-up is part of every target: a fresh clone needs only `make demo` or `make test`.
VENV   ?= .venv
PYTHON ?= python3
BIN    := $(VENV)/bin

.PHONY: demo test bench-smoke clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	# torch first and pinned: the CPU wheel of 2.13.0 is on this machine kind's disk; an unpinned
	# resolve would pull a multi-GB CUDA build.
	$(BIN)/pip install --quiet torch==2.13.0
	$(BIN)/pip install --quiet -e ".[dev]"
	touch $@

demo: $(BIN)/.installed
	$(BIN)/gs launch mission_files/aero.yaml

test: $(BIN)/.installed
	$(BIN)/ruff check groundstation drivers sim_backend tests
	$(BIN)/python -m pytest

bench-smoke: $(BIN)/.installed
	$(BIN)/gs bench formation --trials 1 --patterns circle --steps 20 --samples 256 --out results/smoke

clean:
	rm -rf $(VENV) results
