# The two commands of the README: `make demo` (main job) and `make test` (test suite).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= runs/demo
export MPLBACKEND ?= Agg
export MUJOCO_GL ?= egl

.PHONY: install demo view figures test test-fast lint bench reference clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[sim,dev]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/zmpwalk walk --out $(OUT) --overwrite

# replay the demo run in the browser (after make demo): open http://127.0.0.1:8080/
view: $(STAMP)
	$(BIN)/zmpwalk view $(OUT)

figures: $(STAMP)
	$(BIN)/zmpwalk figures --out figures

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

bench: $(STAMP)
	$(BIN)/zmpwalk bench --json benchmarks/results.json

# docs/reference/config.md and cli.md, generated from the keys' declarations and the parsers
# (tests/test_config_reference.py, tests/test_cli_reference.py)
reference: $(STAMP)
	$(BIN)/zmpwalk config --reference > docs/reference/config.md.tmp
	mv docs/reference/config.md.tmp docs/reference/config.md
	$(BIN)/python -m zmpwalk.cli_reference > docs/reference/cli.md.tmp
	mv docs/reference/cli.md.tmp docs/reference/cli.md

clean:
	rm -rf $(VENV) build *.egg-info src/*.egg-info
