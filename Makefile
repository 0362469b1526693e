# turtlesim2d: `make demo` runs the square mission, `make test` runs every test.
# Both create .venv from environment.txt the first time.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: venv demo test lint lab report clean

venv: $(STAMP)

$(STAMP): environment.txt pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r environment.txt
	$(BIN)/python -m pip install --quiet --no-deps -e .
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/turtlesim2d mission --plot figures/trajectory.png -o figures/trajectory.csv

test: $(STAMP)
	$(BIN)/python -m pytest
	$(BIN)/ruff check turtlesim2d tests $(wildcard benchmarks)

lint: $(STAMP)
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
