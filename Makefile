# turtlesim2d: `make demo` runs the square mission, `make test` runs every test.
# Both create .venv from environment.txt the first time.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: venv demo test test-unprivileged lint lab report bench student clean

venv: $(STAMP)

$(STAMP): environment.txt pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r environment.txt
	$(BIN)/python -m pip install --quiet --no-deps -e .
# Optional jsonschema helper pulled in by jupyter-events: ~2.4 s at every pytest or
# nbconvert start, and nothing here needs it.
	$(BIN)/python -m pip uninstall --quiet -y rfc3987-syntax
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/turtlesim2d mission --plot figures/trajectory.png -o figures/trajectory.csv

test: $(STAMP)
	$(BIN)/python -m pytest
	$(BIN)/ruff check turtlesim2d tests $(wildcard benchmarks)

# The grading runtime's tests (the hostile submissions among them) once more as an
# unprivileged user, the path a student's or a TA's laptop takes (CI runs as root).
# Needs root: makes the throwaway account $(TEST_USER) the first time.
TEST_USER ?= tsgrader
test-unprivileged: $(STAMP)
	id -u $(TEST_USER) >/dev/null 2>&1 || useradd --create-home --shell /bin/sh $(TEST_USER)
	@# the venv's interpreter may live under /root (pyenv): let the account reach it
	case "$$(readlink -f $(BIN)/python)" in /root/*) chmod o+x /root ;; esac
	runuser -u $(TEST_USER) -- sh -c 'cd "$(CURDIR)" && h=$$(mktemp -d) && \
		mkdir -p $$h/numba $$h/mpl && HOME=$$h NUMBA_CACHE_DIR=$$h/numba MPLCONFIGDIR=$$h/mpl \
		$(BIN)/python -m pytest -p no:cacheprovider -q \
		tests/test_hostile.py tests/test_runtime.py tests/test_runtime_ros.py'

# The notebooks in JupyterLab, served from the kit's folder (so ../figures resolves).
lab: $(STAMP)
	$(BIN)/jupyter lab notebooks/01_angle_wrapping.ipynb

# notebooks/05_report.ipynb (your prose; MY_SCRIPT: your closed_loop.py, next to it by
# default) run and exported to ros4_report.pdf here (pip only: nbconvert -> pandoc -> Typst).
# The same for any script: turtlesim2d report closed_loop.py -o ros4_report.pdf (README).
report: $(STAMP)
	$(BIN)/python -m turtlesim2d.report pdf notebooks/05_report.ipynb --execute -o ros4_report.pdf

# The student versions of the notebooks with exercises (solutions removed, checks kept) into
# student/ with otter-grader; the autograder versions stay in build/assign/ (README: "For
# instructors").
student: $(STAMP)
	$(BIN)/python -m turtlesim2d.student build

# The kit against python-control, side by side (not a test): prints and writes
# benchmarks/results.json. About 1 to 2 minutes, most of it the nbval run of the notebooks.
bench: $(STAMP)
	$(BIN)/python benchmarks/bench.py

lint: $(STAMP)
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache student build/assign
