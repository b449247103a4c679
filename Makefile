# hanml — make targets. `make help` lists them.
SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.DEFAULT_GOAL := help
.PHONY: help install lint test test-slow format domains golden plan bench bench-ipc

help: ## list the targets
	@grep -hE '^[a-zA-Z_-]+:.*## ' $(MAKEFILE_LIST) | awk -F ':.*## ' '{printf "  make %-10s %s\n", $$1, $$2}'

$(STAMP): pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	@touch $(STAMP)

install: $(STAMP) ## create .venv and install hanml with its dev tools

lint: $(STAMP) ## ruff and mypy
	$(VENV)/bin/ruff check toolchain tests bench
	$(VENV)/bin/ruff format --check toolchain tests bench
	$(VENV)/bin/mypy

format: $(STAMP) ## apply ruff's formatting and safe fixes
	$(VENV)/bin/ruff check --fix toolchain tests bench
	$(VENV)/bin/ruff format toolchain tests bench

plan: $(STAMP) ## plan the reference mission, step 1, with the default model (route)
	$(VENV)/bin/hanml plan problems/cohoma/step1.toml

test: lint ## lint, then the test suite without the tests marked slow (SLOW=1: with them)
	$(VENV)/bin/pytest $(if $(SLOW),--slow)

test-slow: ## lint, then the whole test suite, slow tests included (about 10 min)
	$(MAKE) test SLOW=1

domains: $(STAMP) ## regenerate domains/cohoma/{natural,optimized}.anml from the templates
	$(PY) -m toolchain.render.golden --domains $(if $(FORCE),--force)

golden: $(STAMP) ## regenerate every committed rendering (domains and reference problems)
	$(PY) -m toolchain.render.golden $(if $(FORCE),--force)

bench: $(STAMP) ## Table 1 measured here (natural, optimized, route, hanml optimize), the second criterion's cost, replanning that keeps jobs, the arena scale table, the size table
	$(PY) -m bench.bench $(BENCH_ARGS)
	$(PY) -m bench.criteria
	$(PY) -m bench.keep
	$(PY) -m bench.scale $(SCALE_ARGS)
	$(PY) -m bench.sizes

bench-ipc: $(STAMP) ## hanml optimize on the IPC 2020 corpus, before and after (60 s per solve)
	$(PY) -m bench.bench --ipc $(BENCH_ARGS)
