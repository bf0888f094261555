# The two commands: `make demo` (a simulated fleet exploring, with the dashboard) and `make test`.
VENV := .venv
BIN := $(VENV)/bin
WORLD ?= thesis-multi
ROBOTS ?= 3

.PHONY: setup demo test lint bench golden clean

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

# The thesis suite on seeds 1-3 against the summaries stored before the architecture change (~20 min).
GOLDEN_OUT ?= .cache/golden
golden: setup
	$(BIN)/octofleet bench --suite thesis --runs 3 --out $(GOLDEN_OUT) --no-progress
	$(BIN)/python -m services.bench.golden check tests/services/bench/golden/thesis-seeds-1-3.json $(GOLDEN_OUT)

clean:
	rm -rf $(VENV) .cache runs
