# Rebuilds every result of Hirao et al., "Frequency Domain Analysis of
# Nonlinear Series Elastic Actuator via Describing Function" (ROBIO 2023).
# Every target below is a real file; `make help` lists the verbs.
#
#   make all                              the paper's actuator, into ./results
#   make all PARAMS=my.toml OUT=mine      your actuator, into mine/results

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DELETE_ON_ERROR:
.SUFFIXES:
MAKEFLAGS += --no-builtin-rules

PARAMS ?= params/paper.toml
OUT ?= .
RES := $(OUT)/results

PYTHON3 ?= python3
VENV := .venv
PY := $(VENV)/bin/python
VENV_STAMP := $(VENV)/installed.stamp

# The modules each group of stages imports. A stage's rule lists its own
# module first, then one of these; tests/test_build.py checks that every
# module a stage imports (transitively) is among its prerequisites.
CORE := pipeline/__init__.py pipeline/stage.py pipeline/params.py pipeline/nsee.py
DESCRIBING := $(CORE) pipeline/describing.py
LINEAR_SEA := $(DESCRIBING) pipeline/linear_sea.py
SIMULATION := $(DESCRIBING) pipeline/simulate.py
DERIVATIONS := $(sort $(wildcard derivations/*.py))

RESULTS := $(RES)/operating_points.csv $(RES)/nseechara.csv $(RES)/derivations.md $(RES)/derivations.tex \
	$(RES)/fa_phs.csv $(RES)/fa_dfs.csv $(RES)/phsresult.csv $(RES)/dfsresult.csv \
	$(RES)/table2.csv $(RES)/table2_interpretations.csv $(RES)/table2.md

.PHONY: all test bench clean help

## all : every result for PARAMS, into OUT (default: the paper, into .)
all: $(RESULTS)

## test : the whole test suite (symbolic, numeric, end-to-end)
test: | $(VENV_STAMP)
	$(PY) -m pytest

## bench : measured speed of the batched pipeline against per-case scipy loops
bench: | $(VENV_STAMP)
	$(PY) -m pipeline.bench $(PARAMS)

## clean : remove what `make all` wrote into OUT (keeps .venv)
clean:
	rm -f $(RESULTS) $(RES)/.*.tmp

## help : this list
help:
	@sed -n 's/^## //p' $(firstword $(MAKEFILE_LIST))

# The environment: recreated from scratch whenever pyproject.toml changes.
# Stages take it as an order-only prerequisite, so reinstalling does not by
# itself rebuild results.
$(VENV_STAMP): pyproject.toml
	rm -rf $(VENV)
	$(PYTHON3) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test]'
	touch $@

$(RES):
	@mkdir -p $@

## results/operating_points.csv : A, N_tau(A) and saturation frequencies per amplitude
$(RES)/operating_points.csv: pipeline/operating_points.py $(LINEAR_SEA) $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.operating_points $(PARAMS) $(RES)

## results/nseechara.csv : torque and stiffness over the design range (Fig. nseechara)
$(RES)/nseechara.csv: pipeline/nseechara.py $(DESCRIBING) $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.nseechara $(PARAMS) $(RES)

## results/derivations.md, .tex : SymPy's verification of every equation, errata first
$(RES)/derivations.md $(RES)/derivations.tex &: derivations/report.py $(filter-out derivations/report.py,$(DERIVATIONS)) $(CORE) data/paper.toml $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m derivations.report $(PARAMS) $(RES)

## results/fa_phs.csv, fa_dfs.csv : frequency responses, both models, both gain definitions
$(RES)/fa_phs.csv $(RES)/fa_dfs.csv &: pipeline/sweep.py $(SIMULATION) $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.sweep $(PARAMS) $(RES)

## results/phsresult.csv, dfsresult.csv : time traces of the paper's cases, both models
$(RES)/phsresult.csv $(RES)/dfsresult.csv &: pipeline/traces.py $(SIMULATION) $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.traces $(PARAMS) $(RES)

## results/table2.csv, table2_interpretations.csv, table2.md : Table II and what it means
$(RES)/table2.csv $(RES)/table2_interpretations.csv $(RES)/table2.md &: pipeline/table2.py $(DESCRIBING) data/paper.toml $(RES)/fa_phs.csv $(RES)/fa_dfs.csv $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.table2 $(PARAMS) $(RES)
