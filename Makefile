# One-command entry points that set themselves up on a fresh machine.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: test demo lint bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

lint: $(STAMP)
	$(BIN)/ruff check approxkit energy robotics tests benchmarks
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

clean:
	rm -rf $(VENV) .approxkit results
