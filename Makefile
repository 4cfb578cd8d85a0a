PY ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test venv clean bench fuzz

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

$(VENV)/.installed: $(BIN)/python pyproject.toml
	$(BIN)/pip install --quiet -e '.[test]'
	touch $@

venv: $(VENV)/.installed

demo: venv
	mkdir -p out
	$(BIN)/traj4d plan paper-fig10 --out out/paper-fig10.json
	$(BIN)/traj4d plot out/paper-fig10.json --scenario paper-fig10 --out out/paper-fig10.png

test: venv
	$(BIN)/python -m pytest -n 2  # two workers: the machines have 2 cores (the suite is about 11 min on one)

bench: venv
	$(BIN)/python bench/paper.py

# the fuzzer's long run (issue 10): a table of outcomes; failures, shrunk, in out/fuzz-found/
FUZZ_EXAMPLES ?= 300
FUZZ_SEED ?= 1
fuzz: venv
	$(BIN)/python bench/fuzz.py --examples $(FUZZ_EXAMPLES) --seed $(FUZZ_SEED)

clean:
	rm -rf $(VENV) out
