# vtenv: the two commands a new user runs are `make demo` and `make test`.
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test test-all lint format bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[dev,rl]'
	touch $(STAMP)

# The contact pre-processor, the plain simulator on the paper's curve case (coupled flexible
# track), then passive vs skyhook vs the shipped coupled-model policy on 3 held-out seeds (10 s
# at 400 km/h on the flexible track): tables printed, files in results/demo/.
demo: $(STAMP)
	$(BIN)/vtenv demo --out results/demo
	$(BIN)/vtenv simulate configs/scenarios/paper_curve_R1000.yaml --out results/demo/curve
	$(BIN)/vtenv evaluate --policy agents/policies/coupled_yaw_damper --baseline passive \
		--baseline skyhook --episodes 3 --quiet --out results/demo/agents \
		--json results/demo/agents/metrics.json

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-all: $(STAMP)
	$(BIN)/python -m pytest -q -m ''

lint: $(STAMP)
	$(BIN)/ruff check vtenv agents tests benchmarks
	$(BIN)/ruff format --check vtenv agents tests benchmarks

format: $(STAMP)
	$(BIN)/ruff format vtenv agents tests benchmarks
	$(BIN)/ruff check --fix vtenv agents tests benchmarks

bench: $(STAMP)
	$(BIN)/vtenv bench

clean:
	rm -rf $(VENV) results .pytest_cache build *.egg-info
