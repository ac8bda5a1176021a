# make all  : virtual environment, install, run the campaigns
# make test : virtual environment, install, test suite
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
CAMPAIGNS := campaigns/flat_los.yaml campaigns/nlos.yaml

.PHONY: all test venv campaigns bench clean

$(BIN)/isac: pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(BIN)/isac

venv: $(BIN)/isac

test: venv
	$(BIN)/python -m pytest

campaigns: venv
	@start=$$(date +%s); $(BIN)/isac run $(CAMPAIGNS); echo "campaigns: $$(( $$(date +%s) - start )) s"

bench: venv
	$(BIN)/isac bench
	$(BIN)/python benchmarks/channel_stage.py

all: campaigns
	@echo "runs: outputs/runs/"

clean:
	rm -rf outputs/runs outputs/cache
