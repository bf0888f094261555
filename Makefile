# The two commands: `make demo` (a simulated fleet exploring, with the dashboard) and `make test`.
VENV := .venv
BIN := $(VENV)/bin
WORLD ?= thesis-multi
ROBOTS ?= 3

.PHONY: setup demo test lint bench clean

setup:
	@bash deploy/setup.sh

demo: setup
	$(BIN)/octofleet up --world $(WORLD) --robots $(ROBOTS)

test: lint
	$(BIN)/python -m pytest -q -p no:cacheprovider

# ruff, then the layer contracts in pyproject.toml ([tool.importlinter]): shared <- sim <- services.
lint: setup
	$(BIN)/ruff check .
	$(BIN)/lint-imports --no-cache --no-logo

bench: setup
	$(BIN)/octofleet bench sim
	$(BIN)/octofleet bench robot

clean:
	rm -rf $(VENV) .cache runs
