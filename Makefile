# Two entry points (see README): `make demo` and `make test`.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin

.PHONY: demo test bench clean

$(BIN)/slipsim: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

demo: $(BIN)/slipsim
	$(BIN)/slipsim run examples/thesis.toml --out runs/thesis --force

test: $(BIN)/slipsim
	$(BIN)/python -m pytest

bench: $(BIN)/slipsim
	$(BIN)/slipsim bench

clean:
	rm -rf $(VENV) runs build src/*.egg-info
