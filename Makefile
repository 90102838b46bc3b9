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
# Each stage's lines together; but the verbs a person watches (a study's
# progress bar, the viewer's address) print as they happen.
ifeq ($(filter study view,$(MAKECMDGOALS)),)
MAKEFLAGS += --output-sync=target
endif
# Every core, unless the command line says how many (-j N).
ifeq ($(filter -j% --jobs%,$(MAKEFLAGS)),)
MAKEFLAGS += -j$(shell nproc 2> /dev/null || echo 1)
endif

PARAMS ?= params/paper.toml
OUT ?= .
RES := $(OUT)/results
FIGS := $(OUT)/paper_figs

# One BLAS thread per stage: stages run in parallel under -j, and the
# small matrices of the harmonic balance gain nothing from more.
export OPENBLAS_NUM_THREADS := 1
export OMP_NUM_THREADS := 1

PYTHON3 ?= python3
VENV := .venv
PY := $(VENV)/bin/python
VENV_STAMP := $(VENV)/installed.stamp
# A stage runs as `$(PY) -m pipeline.<stage>` would, forked from a process
# that has imported numpy, SciPy, matplotlib and the rest once
# (pipeline/build/fork_server.py; NSEA_FORKSERVER=0: a fresh interpreter each).
# Its compiled kernels take one thread (unless NUMBA_NUM_THREADS says how
# many): -j runs the stages side by side, so a kernel's second thread would
# only contend with the other stage.
RUN := NUMBA_NUM_THREADS=$${NUMBA_NUM_THREADS:-1} $(PY) -I -S pipeline/build/fork_server.py
VIEWER_STAMP := $(VENV)/viewer.stamp
# uv installs the same pinned wheels as pip, faster, and byte-compiles them:
# where PYTHONDONTWRITEBYTECODE is set, an uncompiled .venv would make every
# process compile SymPy and SciPy anew. pip itself takes over where uv
# cannot be had.
UV_VERSION := 0.13.8
EXTRAS := .[test]
EXTRAS_VIEWER := .[test,viewer]
define install
$(PY) -m pip install --quiet --disable-pip-version-check uv==$(UV_VERSION) \
  && $(VENV)/bin/uv pip install --quiet --compile-bytecode --python $(PY) -e '$(1)' \
  || { echo "uv not available: installing with pip" >&2; $(PY) -m pip install --quiet --disable-pip-version-check -e '$(1)'; }
endef

# The stages' rules, and the lists RESULTS and PAPER_FIGS, come from the
# stage modules: each declares what it writes and reads (pipeline/build/graph.py),
# and its prerequisites are the modules it imports. Written on the system
# Python (stdlib only) whenever a module changes, or one is added to the
# folders pipeline/build/graph.py's SOURCES reads.
SOURCES := $(wildcard pipeline/*.py pipeline/*/*.py derivations/*.py)
# With them, what it read of each module (build/graph_cache.json), which the
# stages that list every stage read instead of parsing the modules again.
GRAPH := build/graph.mk
$(GRAPH) build/graph_cache.json &: pipeline/build/graph.py pipeline/model/result_names.py $(SOURCES)
	@mkdir -p $(@D)
	@$(PYTHON3) -m pipeline.build.graph > $(GRAPH).tmp && mv $(GRAPH).tmp $(GRAPH)

# The modules byte-compiled (into their __pycache__), as the venv's are, and
# for the same reason: where PYTHONDONTWRITEBYTECODE is set, as on this
# machine, no import writes them, and every stage would compile the modules
# it imports from source. Every stage waits for this (order-only); it
# recompiles only what changed.
BYTECODE := build/bytecode.stamp
$(BYTECODE): $(SOURCES) | $(VENV_STAMP)
	@mkdir -p $(@D)
	@$(PY) -m compileall -q pipeline derivations && touch $@
include $(GRAPH)

.PHONY: all test bench clean help view test-viewer study

## all : every result, figure and table for PARAMS, into OUT (default: the paper, into .)
all: $(RESULTS) $(PAPER_FIGS)

## test : the whole test suite (symbolic, numeric, end-to-end)
test: | $(VENV_STAMP)
	$(PY) -m pytest

## bench : measured speed of the pipeline against per-case scipy loops and the algorithms it replaced
bench: | $(VENV_STAMP)
	$(PY) -m pipeline.tools.bench $(PARAMS)

## study : a study over many actuators on Dask (STUDY=file.toml; into STUDY_OUT, default studies_out/<name>; SCHEDULER=ADDR: a cluster's)
STUDY ?= studies/paper_tolerance.toml
STUDY_OUT ?= studies_out/$(basename $(notdir $(STUDY)))
study: | $(VENV_STAMP)
	$(PY) -m pipeline.tools.study $(STUDY) --out $(STUDY_OUT) $(if $(SCHEDULER),--scheduler $(SCHEDULER)) $(if $(WORKERS),--workers $(WORKERS))

## view : browse OUT's traces.rrd: the native viewer on a display, else the web viewer on 127.0.0.1 (WEB=1: web anyway; BIND=ADDR, WEB_PORT=, GRPC_PORT=)
view: $(RES)/traces.rrd | $(VENV_STAMP)
	@$(PY) -m pipeline.tools.view $< $(if $(filter-out 0,$(WEB)),--web) $(if $(BIND),--bind $(BIND)) $(if $(WEB_PORT),--web-port $(WEB_PORT)) $(if $(GRPC_PORT),--grpc-port $(GRPC_PORT))

## test-viewer : OUT's traces.rrd in headless Chromium (installs chromium, tesseract, playwright); screenshots to OUT/paper_figs/viewer/
test-viewer: $(RES)/traces.rrd $(VIEWER_STAMP) | $(FIGS)
	VIEWER_RRD=$(RES)/traces.rrd VIEWER_SHOTS=$(FIGS)/viewer VIEWER_PARAMS=$(PARAMS) $(PY) -m pytest -n 0 -m viewer -p no:cacheprovider tests/test_viewer.py

# What the browser test needs beyond .venv: Debian's chromium and tesseract
# (apt-get, as root), and the viewer extra (playwright, no browser download).
$(VIEWER_STAMP): pyproject.toml | $(VENV_STAMP)
	@command -v chromium > /dev/null && command -v tesseract > /dev/null || { \
	  [ "$$(id -u)" = 0 ] || { echo "test-viewer: needs Debian's chromium and tesseract-ocr: run as root, or apt-get install chromium tesseract-ocr" >&2; exit 2; }; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium tesseract-ocr > /dev/null; }
	$(call install,$(EXTRAS_VIEWER))
	touch $@

## clean : remove what `make all` wrote into OUT (keeps .venv)
clean:
	rm -f $(RESULTS) $(RES)/.*.tmp $(PAPER_FIGS) $(FIGS)/.*.tmp
	rm -rf $(FIGS)/viewer

## help : this list
help:
	@sed -n 's/^## //p' $(firstword $(MAKEFILE_LIST))

# The environment: recreated from scratch whenever pyproject.toml changes.
# Stages take it as an order-only prerequisite, so reinstalling does not by
# itself rebuild results.
$(VENV_STAMP): pyproject.toml
	rm -rf $(VENV)
	$(PYTHON3) -m venv $(VENV)
	$(call install,$(EXTRAS))
	touch $@

# A stage makes the folder it writes into. As a job of its own, ahead of every
# stage, a new OUT's folder let -j start the stages out of the lists' order
# (the figures first, each importing matplotlib while the fork server did).
$(FIGS):
	@mkdir -p $@
