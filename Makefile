# One entry point for set-up, tests and the main job. Every target creates the local
# virtual environment on first use: torch's CPU wheel first, then the package.
PYTHON ?= python3.11
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

export SDL_VIDEODRIVER ?= dummy
export SDL_AUDIODRIVER ?= dummy
export PYGAME_HIDE_SUPPORT_PROMPT ?= 1
export OMP_NUM_THREADS ?= 1
export MKL_NUM_THREADS ?= 1
export WANDB_MODE ?= disabled
# Token authentication for the local Ray as for clusters: ray.init() generates the token into
# ~/.ray/auth_token on first use, no step needed; a cluster joined by --address needs its token.
export RAY_AUTH_MODE ?= token
export RAY_USAGE_STATS_ENABLED ?= 0
export NO_MKDOCS_2_WARNING ?= 1

.PHONY: venv test test-fast test-slow run lint typecheck docs docs-serve benchmarks clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet "torch==2.13.0"
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

venv: $(STAMP)

## The whole test suite: the fast tier, then the tier that starts Ray.
test: test-fast test-slow

test-fast: $(STAMP)
	$(BIN)/python -m pytest -m "not slow" -q

test-slow: $(STAMP)
	$(BIN)/python -m pytest -m slow -q

## The main job: DreamerV2 and PPO over seeds on the embedded local Ray, quick budget.
run: $(STAMP)
	$(BIN)/python -m auv_ray.tune --sweep seeds --budget quick

## Style: the formatter's verdict, then the linter (line length 100, complexity <= 12).
LINT_PATHS := auv_ray tests benchmarks scripts docker setup.py

lint: $(STAMP)
	$(BIN)/python -m ruff format --check $(LINT_PATHS)
	$(BIN)/python -m ruff check $(LINT_PATHS)

## Types: mypy over the package, strict for the env and the public settings ([tool.mypy] in
## pyproject.toml says which modules are checked how and why).
typecheck: $(STAMP)
	$(BIN)/python -m mypy auv_ray

## The documentation site: tables regenerated from benchmarks/results/ and the sweep files, then
## built offline into site/ (strict: a broken link or a missing page is an error).
docs: $(STAMP)
	$(BIN)/python scripts/docs_tables.py
	$(BIN)/python -m mkdocs build --strict

docs-serve: $(STAMP)
	$(BIN)/python scripts/docs_tables.py
	$(BIN)/python -m mkdocs serve

benchmarks: $(STAMP)
	$(BIN)/python benchmarks/env_step.py
	$(BIN)/python benchmarks/dreamer_update.py

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis .mypy_cache site
