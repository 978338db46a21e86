PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench corpus handover windows clean

$(BIN)/python:
	@command -v $(PY) >/dev/null 2>&1 || { echo "python3.11 not found; set PY=/path/to/python3.11"; exit 2; }
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -q -e ".[test]"
	$(BIN)/python -m pip install -q -e ".[test,opensim]" || echo "note: the optional opensim package did not install here; its cross-checks will be skipped"
	@touch $(STAMP)

demo: $(STAMP)
	mkdir -p out
	$(BIN)/gaitfd run --out out/demo --seed 1 --force

test: $(STAMP)
	$(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_dynamics.py
	$(BIN)/python benchmarks/bench_simulate.py
	$(BIN)/python benchmarks/bench_batch.py

corpus: $(STAMP)
	$(BIN)/python benchmarks/corpus.py

handover: $(STAMP)
	$(BIN)/python benchmarks/handover.py

windows: $(STAMP)
	$(BIN)/python benchmarks/windows.py --corpus-run

clean:
	rm -rf $(VENV) out .pytest_cache
