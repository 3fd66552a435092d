# Two commands do all the set-up on a fresh machine:
#   make demo   installs into .venv and runs the main job (a quick pendulum reproduction)
#   make test   installs into .venv and runs lint, type checks and the whole test suite
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl

.PHONY: install demo test lint typecheck unit system reproduce bench constraints clean

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -c constraints.txt -e ".[dev]"
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/latr reproduce pendulum --quick --out runs/demo

lint: $(STAMP)
	$(BIN)/ruff check src tests scripts
	$(BIN)/ruff format --check src tests scripts

typecheck: $(STAMP)
	$(BIN)/mypy

# Debian packages some tests use (espeak-ng: the spoken request; chromium: the browser console's
# end-to-end test, driven by Playwright); installed when run as root, else those tests skip and
# say why
system:
	@command -v espeak-ng >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    (apt-get update -qq && apt-get install -y -qq espeak-ng >/dev/null) \
	      || echo "espeak-ng could not be installed: the speech tests will skip"; \
	  else echo "espeak-ng is missing (apt-get install espeak-ng): the speech tests will skip"; fi; }
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    (apt-get update -qq && apt-get install -y -qq chromium >/dev/null) \
	      || echo "chromium could not be installed: the browser console's test will skip"; \
	  else echo "chromium is missing (apt-get install chromium): the browser test will skip"; fi; }

unit: $(STAMP) system
	$(BIN)/pytest -n 2 -q

test: lint typecheck unit

reproduce: $(STAMP)
	$(BIN)/latr reproduce pendulum --out docs/results/pendulum/run

bench: $(STAMP)
	$(BIN)/latr bench

constraints:
	$(BIN)/pip freeze --exclude-editable > constraints.txt

clean:
	rm -rf $(VENV) runs .pytest_cache .mypy_cache .ruff_cache
