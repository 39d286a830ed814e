# Two entry points (see README): `make demo` and `make test`.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin

.PHONY: demo test browser bench clean

$(BIN)/slipsim: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

demo: $(BIN)/slipsim
	$(BIN)/slipsim run examples/thesis.toml --out runs/thesis --force
	$(BIN)/slipsim analyze runs/thesis
	$(BIN)/slipsim plot runs/thesis
	$(BIN)/slipsim report runs/thesis

test: $(BIN)/slipsim browser
	$(BIN)/python -m pytest

# The report's browser test drives Debian's chromium through chromedriver (as root: CI).
browser:
	@command -v chromium >/dev/null && command -v chromedriver >/dev/null || \
	if [ "$$(id -u)" = 0 ]; then \
		apt-get update -qq >/dev/null && \
		DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null; \
	else \
		echo "note: install chromium and chromium-driver (apt) for the report's browser test"; \
	fi

bench: $(BIN)/slipsim
	$(BIN)/slipsim bench

clean:
	rm -rf $(VENV) runs build src/*.egg-info
