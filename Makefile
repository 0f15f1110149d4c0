# Two commands on a fresh machine: `make run` and `make test` (both create .venv if needed).
PYTHON ?= python3
VENV   ?= .venv
BIN     = $(VENV)/bin
STAMP   = $(VENV)/.installed
CONFIG ?= configs/pipeline.yaml
CORES  ?= 2

.PHONY: run test test-slow lint format bench validation clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

## run: the default pipeline on the shipped configs, writing results/
run: $(STAMP)
	PATH="$(abspath $(BIN)):$$PATH" $(BIN)/snakemake --snakefile workflows/Snakefile --configfile $(CONFIG) --cores $(CORES)

## test: lint, format check and the test suite (slow physics runs excluded)
test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python -m pytest

## test-slow: only the long physics runs
test-slow: $(STAMP)
	$(BIN)/python -m pytest -m slow

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

## bench: print the benchmark figures quoted in the README
bench: $(STAMP)
	$(BIN)/python benchmarks/bench_cooling.py
	$(BIN)/python benchmarks/bench_sh03.py
	$(BIN)/python benchmarks/bench_sph.py
	$(BIN)/python benchmarks/bench_grid.py
	$(BIN)/python benchmarks/bench_threads.py
	$(BIN)/python benchmarks/bench_post.py
	$(BIN)/python benchmarks/bench_gravity.py

## validation: rewrite docs/VALIDATION.md from fresh runs (a few minutes; VALIDATION_FLAGS=--full
## adds the large runs)
validation: $(STAMP)
	$(BIN)/python benchmarks/validation.py $(VALIDATION_FLAGS)

## clean: the venv, results and caches, numba's compiled kernels included (numba does not
## see edits to functions that a cached kernel calls from another file)
clean:
	rm -rf $(VENV) results .snakemake .pytest_cache .ruff_cache
	find hydrotools benchmarks -name '*.nbi' -delete -o -name '*.nbc' -delete
