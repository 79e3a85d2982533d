# One-command entry points that set themselves up on a fresh machine.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: test demo lint bench mutate clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

lint: $(STAMP)
	$(BIN)/ruff check approxkit energy robotics tests benchmarks tools
	$(BIN)/mypy

test: lint
	$(BIN)/pytest

demo: $(STAMP)
	$(BIN)/approxkit reproduce

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[bench,distributed]'
	$(BIN)/python benchmarks/overhead.py
	$(BIN)/python benchmarks/meters.py
	$(BIN)/python benchmarks/astar_peers.py
	$(BIN)/python benchmarks/conflicts.py
	$(BIN)/python benchmarks/verify_scale.py
	$(BIN)/python benchmarks/render_docs.py

# mutation testing (mutmut), suite by suite; about an hour on a shared 2-core machine, so not in CI
mutate: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[mutate]'
	$(BIN)/python tools/mutate.py --fresh

clean:
	rm -rf $(VENV) .approxkit results .mutants
