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
MAKEFLAGS += --no-builtin-rules --output-sync=target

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
VIEWER_STAMP := $(VENV)/viewer.stamp

# The modules each group of stages imports. A stage's rule lists its own
# module first, then one of these; tests/test_build.py checks that every
# module a stage imports (transitively) is among its prerequisites.
CORE := pipeline/__init__.py pipeline/stage.py pipeline/numbering.py pipeline/vocabulary.py pipeline/markdown.py data/paper.toml pipeline/params/__init__.py pipeline/budget.py pipeline/nsee.py pipeline/roots.py pipeline/describing.py
LINEAR_SEA := $(CORE) pipeline/linear_sea.py
SIMULATION := $(CORE) pipeline/simulate.py
STEADY_STATE := $(SIMULATION) pipeline/first_harmonic.py pipeline/multiharmonic.py
DERIVATIONS := $(sort $(wildcard derivations/*.py))
FIGURE_CORE := pipeline/figures/__init__.py pipeline/figures/style.py $(CORE)

STEPPED := $(RES)/stepped_sweeps.csv $(RES)/stepped_jumps.csv $(RES)/stepped_drift.csv $(RES)/stepped_sweep_traces.npy
RESULTS := $(RES)/operating_points.csv $(RES)/nseechara.csv $(RES)/derivations.md $(RES)/derivations.tex $(RES)/derivations.json \
	$(RES)/fa_phs.csv $(RES)/fa_dfs.csv $(RES)/phsresult.csv $(RES)/dfsresult.csv \
	$(RES)/table2.csv $(RES)/table2_interpretations.csv $(RES)/table2.md \
	$(RES)/dfaccuracy.csv $(RES)/nfr_branches.csv $(RES)/nfr_pieces.csv $(STEPPED) $(RES)/folds.csv $(RES)/bandwidth.csv $(RES)/nfr.md \
	$(RES)/lpv.json $(RES)/lpv_bode.csv $(RES)/design_chart.csv $(RES)/controller.csv $(RES)/controller_response.csv $(RES)/claims.json $(RES)/traces.rrd

# Figure stems computed from the modules: one module per paper figure.
FIGURE_STEMS := sea nsee fbs phs nseechara phsresult fa_phs dfsresult fa_dfs zcf nfr dfaccuracy lpvbode design control
# Figures drawn once per gain definition too (<stem>_<definition>).
BY_GAIN = $(foreach g,eq_gain_window steady_state,$(FIGS)/$(1)_$(g).pdf $(FIGS)/$(1)_$(g).png)
FIGURES := $(foreach s,$(FIGURE_STEMS),$(FIGS)/$(s).pdf $(FIGS)/$(s).png) \
	$(foreach s,phsresult fa_phs dfsresult fa_dfs,$(call BY_GAIN,$(s)))
PAPER_FIGS := $(FIGURES) $(foreach s,phypara zcf,$(FIGS)/$(s).csv $(FIGS)/$(s).md $(FIGS)/$(s).tex) \
	$(FIGS)/manifest.json $(FIGS)/REPORT.md

.PHONY: all test bench clean help view test-viewer

## all : every result, figure and table for PARAMS, into OUT (default: the paper, into .)
all: $(RESULTS) $(PAPER_FIGS)

## test : the whole test suite (symbolic, numeric, end-to-end)
test: | $(VENV_STAMP)
	$(PY) -m pytest

## bench : measured speed of the batched pipeline against per-case scipy loops
bench: | $(VENV_STAMP)
	$(PY) -m pipeline.bench $(PARAMS)

## view : browse OUT's traces.rrd: the native viewer on a display, else the web viewer on 127.0.0.1 (WEB=1: web anyway; BIND=ADDR, WEB_PORT=, GRPC_PORT=)
view: $(RES)/traces.rrd | $(VENV_STAMP)
	@$(PY) -m pipeline.view $< $(if $(filter-out 0,$(WEB)),--web) $(if $(BIND),--bind $(BIND)) $(if $(WEB_PORT),--web-port $(WEB_PORT)) $(if $(GRPC_PORT),--grpc-port $(GRPC_PORT))

## test-viewer : OUT's traces.rrd in headless Chromium (installs chromium, tesseract, playwright); screenshots to OUT/paper_figs/viewer/
test-viewer: $(RES)/traces.rrd $(VIEWER_STAMP) | $(FIGS)
	VIEWER_RRD=$(RES)/traces.rrd VIEWER_SHOTS=$(FIGS)/viewer VIEWER_PARAMS=$(PARAMS) $(PY) -m pytest -m viewer -p no:cacheprovider tests/test_viewer.py

# What the browser test needs beyond .venv: Debian's chromium and tesseract
# (apt-get, as root), and the viewer extra (playwright, no browser download).
$(VIEWER_STAMP): pyproject.toml | $(VENV_STAMP)
	@command -v chromium > /dev/null && command -v tesseract > /dev/null || { \
	  [ "$$(id -u)" = 0 ] || { echo "test-viewer: needs Debian's chromium and tesseract-ocr: run as root, or apt-get install chromium tesseract-ocr" >&2; exit 2; }; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium tesseract-ocr > /dev/null; }
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test,viewer]'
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
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test]'
	touch $@

$(RES) $(FIGS):
	@mkdir -p $@

## results/operating_points.csv : A, N_tau(A) and saturation frequencies per amplitude
$(RES)/operating_points.csv: pipeline/operating_points.py $(LINEAR_SEA) $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.operating_points $(PARAMS) $(RES)

## results/nseechara.csv : torque and stiffness over the design range (Fig. nseechara)
$(RES)/nseechara.csv: pipeline/nseechara.py $(CORE) $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.nseechara $(PARAMS) $(RES)

## results/derivations.md, .tex, .json : SymPy's verification of every equation, errata first
$(RES)/derivations.md $(RES)/derivations.tex $(RES)/derivations.json &: derivations/report.py $(filter-out derivations/report.py,$(DERIVATIONS)) $(CORE) data/paper.toml $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m derivations.report $(PARAMS) $(RES)

## results/fa_phs.csv, fa_dfs.csv : frequency responses, both models, both gain definitions
$(RES)/fa_phs.csv $(RES)/fa_dfs.csv &: pipeline/sweep.py $(SIMULATION) $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.sweep $(PARAMS) $(RES)

## results/phsresult.csv, dfsresult.csv : time traces of the paper's cases, both models
$(RES)/phsresult.csv $(RES)/dfsresult.csv &: pipeline/traces.py $(SIMULATION) $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.traces $(PARAMS) $(RES)

## results/table2.csv, table2_interpretations.csv, table2.md : Table II and what it means
$(RES)/table2.csv $(RES)/table2_interpretations.csv $(RES)/table2.md &: pipeline/table2.py pipeline/crossings.py $(CORE) data/paper.toml $(RES)/fa_phs.csv $(RES)/fa_dfs.csv $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.table2 $(PARAMS) $(RES)

## results/dfaccuracy.csv : eq. (mac) and eq. (df) against the exact law and its DF (beyond the paper)
$(RES)/dfaccuracy.csv: pipeline/dfaccuracy.py $(CORE) $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.dfaccuracy $(PARAMS) $(RES)

## results/nfr_branches.csv, nfr_pieces.csv : steady-state branches (DF balances, the exact model's harmonic balance) and where each piece ends
$(RES)/nfr_branches.csv $(RES)/nfr_pieces.csv &: pipeline/nfr_branches.py pipeline/stage.py $(STEADY_STATE) $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.nfr_branches $(PARAMS) $(RES)

## results/stepped_sweeps.csv, stepped_jumps.csv, stepped_drift.csv, stepped_sweep_traces.npy : stepped up/down sweeps in time, and where their drift goes
$(STEPPED) &: pipeline/stepped_sweep.py pipeline/first_harmonic.py pipeline/crossings.py $(SIMULATION) $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.stepped_sweep $(PARAMS) $(RES)

## results/folds.csv, bandwidth.csv, nfr.md : jump frequencies of every method, and the steady-state bandwidth
$(RES)/folds.csv $(RES)/bandwidth.csv $(RES)/nfr.md &: pipeline/nfr.py pipeline/crossings.py $(SIMULATION) $(RES)/nfr_branches.csv $(RES)/nfr_pieces.csv $(RES)/stepped_sweeps.csv $(RES)/stepped_jumps.csv $(RES)/stepped_drift.csv $(RES)/fa_phs.csv $(RES)/fa_dfs.csv $(RES)/table2.csv $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.nfr $(PARAMS) $(RES)

## results/claims.json : every claim of the paper's text judged (verdict, evidence, condition), and the numbers beyond it
$(RES)/claims.json: pipeline/claims.py pipeline/crossings.py $(CORE) data/paper.toml $(RES)/operating_points.csv $(RES)/nseechara.csv $(RES)/phsresult.csv $(RES)/dfsresult.csv $(RES)/table2.csv $(RES)/fa_phs.csv $(RES)/fa_dfs.csv $(RES)/bandwidth.csv $(RES)/folds.csv $(RES)/dfaccuracy.csv $(RES)/controller.csv $(RES)/derivations.json $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.claims $(PARAMS) $(RES)

## results/lpv.json, lpv_bode.csv : eq. (lpv) as state-space models on a grid of A, and their Bode family
$(RES)/lpv.json $(RES)/lpv_bode.csv &: pipeline/lpv.py $(LINEAR_SEA) $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.lpv $(PARAMS) $(RES)

## results/design_chart.csv : saturation frequency against torque amplitude, DF, secant and linear spring
$(RES)/design_chart.csv: pipeline/design_chart.py $(LINEAR_SEA) $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.design_chart $(PARAMS) $(RES)

## results/controller.csv, controller_response.csv : scheduled vs fixed-gain torque control on the exact model
$(RES)/controller.csv $(RES)/controller_response.csv &: pipeline/controller.py $(SIMULATION) $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.controller $(PARAMS) $(RES)

# Figures: each reads results/ only.
## paper_figs/sea.pdf, .png : Fig. sea, the simplified SEA
$(FIGS)/sea.pdf $(FIGS)/sea.png &: pipeline/figures/sea.py pipeline/figures/diagrams.py $(FIGURE_CORE) $(RES)/operating_points.csv $(PARAMS) | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.sea $(PARAMS) $(RES) $(FIGS)

## paper_figs/nsee.pdf, .png : Fig. nsee, the NSEE to scale
$(FIGS)/nsee.pdf $(FIGS)/nsee.png &: pipeline/figures/nsee.py pipeline/figures/diagrams.py $(FIGURE_CORE) $(RES)/operating_points.csv $(PARAMS) | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.nsee $(PARAMS) $(RES) $(FIGS)

## paper_figs/fbs.pdf, .png : Fig. fbs, the feedback system with N_tau(A)
$(FIGS)/fbs.pdf $(FIGS)/fbs.png &: pipeline/figures/fbs.py pipeline/figures/diagrams.py $(FIGURE_CORE) $(PARAMS) | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.fbs $(PARAMS) $(RES) $(FIGS)

## paper_figs/phs.pdf, .png : Fig. phs, the physical model
$(FIGS)/phs.pdf $(FIGS)/phs.png &: pipeline/figures/phs.py pipeline/figures/diagrams.py $(FIGURE_CORE) $(PARAMS) | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.phs $(PARAMS) $(RES) $(FIGS)

## paper_figs/nseechara.pdf, .png : Fig. nseechara, stiffness and torque
$(FIGS)/nseechara.pdf $(FIGS)/nseechara.png &: pipeline/figures/nseechara.py $(FIGURE_CORE) $(RES)/nseechara.csv $(PARAMS) | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.nseechara $(PARAMS) $(RES) $(FIGS)

TRACE_FIGURE := pipeline/figures/time_traces.py pipeline/figures/frequency_response.py $(FIGURE_CORE) $(CORE) $(RES)/phsresult.csv $(RES)/dfsresult.csv $(RES)/table2.csv $(PARAMS)
## paper_figs/phsresult.pdf, .png : Fig. phsresult (a)-(d), physical model traces
$(FIGS)/phsresult.pdf $(FIGS)/phsresult.png $(call BY_GAIN,phsresult) &: pipeline/figures/phsresult.py $(TRACE_FIGURE) | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.phsresult $(PARAMS) $(RES) $(FIGS)

## paper_figs/dfsresult.pdf, .png : Fig. dfsresult (a)-(d), DF over physical
$(FIGS)/dfsresult.pdf $(FIGS)/dfsresult.png $(call BY_GAIN,dfsresult) &: pipeline/figures/dfsresult.py $(TRACE_FIGURE) | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.dfsresult $(PARAMS) $(RES) $(FIGS)

GAIN_FIGURE := pipeline/figures/frequency_response.py $(FIGURE_CORE) $(CORE) $(RES)/table2.csv $(PARAMS)
## paper_figs/fa_phs.pdf, .png : Fig. fa_phs, physical gains
$(FIGS)/fa_phs.pdf $(FIGS)/fa_phs.png $(call BY_GAIN,fa_phs) &: pipeline/figures/fa_phs.py $(GAIN_FIGURE) $(RES)/fa_phs.csv | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.fa_phs $(PARAMS) $(RES) $(FIGS)

## paper_figs/fa_dfs.pdf, .png : Fig. fa_dfs, DF gains
$(FIGS)/fa_dfs.pdf $(FIGS)/fa_dfs.png $(call BY_GAIN,fa_dfs) &: pipeline/figures/fa_dfs.py $(GAIN_FIGURE) $(RES)/fa_dfs.csv | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.fa_dfs $(PARAMS) $(RES) $(FIGS)

## paper_figs/zcf.pdf, .png : Table II as a figure: the paper's rows, the reproduction, every interpretation's spread, the steady-state bandwidths
$(FIGS)/zcf.pdf $(FIGS)/zcf.png &: pipeline/figures/zcf.py $(FIGURE_CORE) $(RES)/table2.csv $(RES)/table2_interpretations.csv $(RES)/bandwidth.csv $(PARAMS) | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.zcf $(PARAMS) $(RES) $(FIGS)

## paper_figs/nfr.pdf, .png : beyond:nfr, steady-state branches, folds and stepped sweeps per amplitude
$(FIGS)/nfr.pdf $(FIGS)/nfr.png &: pipeline/figures/nfr.py $(FIGURE_CORE) $(CORE) $(RES)/nfr_branches.csv $(RES)/nfr_pieces.csv $(RES)/bandwidth.csv $(RES)/table2.csv $(RES)/stepped_sweeps.csv $(RES)/fa_phs.csv $(RES)/fa_dfs.csv $(PARAMS) | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.nfr $(PARAMS) $(RES) $(FIGS)

## paper_figs/dfaccuracy.pdf, .png : beyond:dfaccuracy, eq. (mac) and eq. (df) against the exact law
$(FIGS)/dfaccuracy.pdf $(FIGS)/dfaccuracy.png &: pipeline/figures/dfaccuracy.py $(FIGURE_CORE) $(RES)/dfaccuracy.csv $(RES)/nfr_branches.csv $(PARAMS) | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.dfaccuracy $(PARAMS) $(RES) $(FIGS)

## paper_figs/lpvbode.pdf, .png : beyond:lpvbode, the Bode family of eq. (lpv) over A
$(FIGS)/lpvbode.pdf $(FIGS)/lpvbode.png &: pipeline/figures/lpvbode.py $(FIGURE_CORE) $(RES)/lpv_bode.csv $(RES)/lpv.json $(PARAMS) | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.lpvbode $(PARAMS) $(RES) $(FIGS)

## paper_figs/design.pdf, .png : beyond:design, saturation frequency and bandwidth against torque amplitude
$(FIGS)/design.pdf $(FIGS)/design.png &: pipeline/figures/design.py $(FIGURE_CORE) $(RES)/design_chart.csv $(RES)/bandwidth.csv $(RES)/table2.csv $(PARAMS) | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.design $(PARAMS) $(RES) $(FIGS)

## paper_figs/control.pdf, .png : beyond:control, closed-loop response, bandwidth and tracking error of both controllers
$(FIGS)/control.pdf $(FIGS)/control.png &: pipeline/figures/control.py pipeline/figures/frequency_response.py $(FIGURE_CORE) $(CORE) $(RES)/controller.csv $(RES)/controller_response.csv $(PARAMS) | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.control $(PARAMS) $(RES) $(FIGS)

## paper_figs/phypara.*, zcf.* : Tables I and II as CSV, Markdown, LaTeX
$(foreach s,phypara zcf,$(FIGS)/$(s).csv $(FIGS)/$(s).md $(FIGS)/$(s).tex) &: pipeline/figures/tables.py $(FIGURE_CORE) $(RES)/table2.csv $(PARAMS) | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.tables $(PARAMS) $(RES) $(FIGS)

## paper_figs/manifest.json, REPORT.md : every label's files, and the paper's claims checked
$(FIGS)/manifest.json $(FIGS)/REPORT.md &: pipeline/figures/report.py pipeline/figures/frequency_response.py $(FIGURE_CORE) $(CORE) data/paper.toml $(filter-out $(RES)/traces.rrd,$(RESULTS)) $(PARAMS) | $(VENV_STAMP) $(FIGS)
	@$(PY) -m pipeline.figures.report $(PARAMS) $(RES) $(FIGS)

## results/traces.rrd : every time trace, both models, the NSEE in motion, a ready layout
$(RES)/traces.rrd: pipeline/recording.py $(SIMULATION) $(RES)/phsresult.csv $(RES)/dfsresult.csv $(RES)/operating_points.csv $(RES)/table2.md $(STEPPED) $(RES)/nfr.md $(PARAMS) | $(VENV_STAMP) $(RES)
	@$(PY) -m pipeline.recording $(PARAMS) $(RES)
