PY ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test venv clean bench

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
	$(BIN)/python -m pytest

bench: venv
	$(BIN)/python bench/paper.py

clean:
	rm -rf $(VENV) out
