# fricobs: the README's two commands are `make run` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
FRICOBS := $(BIN)/fricobs

.PHONY: run test test-slow lint bench clean install dev chapter2 chapter3 chapter4 chapter5 chapter6 thesis report
.PHONY: thesis-check
.PHONY: ci-sweeps bench-peers

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(VENV)/.installed-dev: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $@ $(VENV)/.installed

install: $(VENV)/.installed
dev: $(VENV)/.installed-dev

## run: the main job on the packaged default config (thesis figure 4.13)
run: $(VENV)/.installed
	$(FRICOBS) critical-gain
	$(FRICOBS) simulate -o results/default.h5 --plot

## test: install the dev extras and run the suite on every core (pytest-xdist; TEST_WORKERS=1: serial),
## all but the tests marked slow (the long documentation examples as written, a few long branches)
## test-slow: the tests marked slow (CI runs both: .ci/run)
TEST_WORKERS ?= auto
# --dist loadfile: a file's tests share a worker, so that on a fresh clone the two workers compile fewer of the
# same kernels (most of a fresh clone's test time is numba compiling them once)
# one BLAS thread per process: the suite runs a worker per core, and threaded BLAS on top of them turns small
# matrix products into milliseconds of contention (an expm of a 3 x 3 matrix took 1 ms)
PYTEST = OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 $(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile
test: $(VENV)/.installed-dev
	$(PYTEST) -m "not slow"

test-slow: $(VENV)/.installed-dev
	$(PYTEST) -m slow

## bench: fricobs against plain scipy.integrate.solve_ivp scripts, side by side (bench/RESULTS*.md)
bench: $(VENV)/.installed-dev
	$(BIN)/python bench/run.py
	$(BIN)/python bench/sampled.py --output bench/RESULTS-sampled.md
	$(BIN)/python bench/further.py --output bench/RESULTS-further.md
	$(BIN)/python bench/arm.py --output bench/RESULTS-arm.md
	$(BIN)/python bench/continuation.py --output bench/RESULTS-continuation.md
	$(BIN)/python bench/sweep.py --output bench/RESULTS-sweep.md
	$(BIN)/python bench/cold_start.py --output bench/RESULTS-cold-start.md

## bench-peers: the optional peers of make bench (bench/peers.py, bench/continuation.py): AUTO-07p through bifpy (it
## builds AUTO's Fortran sources with Debian's gfortran), numbalsoda (LSODA, DOP853), CasADi (CVODES); bench-only
## peers, not dependencies of fricobs
bench-peers: $(VENV)/.installed-dev
	command -v gfortran >/dev/null || (apt-get update && apt-get install -y gfortran)
	$(BIN)/python -m pip install --quiet bifpy numbalsoda casadi

## lint: ruff on the sources and tests, mypy on the public API (the files and settings of [tool.mypy] in pyproject.toml)
lint: $(VENV)/.installed-dev
	$(BIN)/ruff check src tests
	$(BIN)/mypy

## chapter2 ... chapter6: reproduce one thesis chapter into results/chapterN/ (REPORT.md, figures);
## reruns reuse results whose config has not changed (QUICK=1: the reduced run of the test suite;
## THESIS_OUT=DIR: into DIR/chapterN/ instead of results/)
CHAPTERS := 2 3 4 5 6
THESIS_OUT ?= results
REPRODUCE = $(FRICOBS) reproduce --out $(THESIS_OUT) $(if $(QUICK),--quick)

$(addprefix chapter,$(CHAPTERS)): chapter%: $(VENV)/.installed
	@start=$$(date +%s); $(REPRODUCE) --chapter $* && echo "make $@: $$(( $$(date +%s) - start )) s"

## report: assemble results/chapterN/ into results/REPORT.md and results/REPORT.html
report: $(VENV)/.installed
	$(FRICOBS) report --out $(THESIS_OUT)

## thesis: every chapter, then the report; fails (after all of them) if a chapter or the report does
thesis: $(VENV)/.installed
	@start=$$(date +%s); failed=0; for n in $(CHAPTERS); do $(REPRODUCE) --chapter $$n || failed=1; done; \
	$(FRICOBS) report --out $(THESIS_OUT) || failed=1; \
	echo "make thesis: $$(( $$(date +%s) - start )) s"; exit $$failed

## thesis-check: every row of THESIS_OUT/chapterN/chapter.json (after make thesis) has the status its chapter
## declares: agree; new where the thesis leaves it open; disagree only with the chapter's reason the thesis is wrong
## (QUICK=1: the reduced run, where a row may also disagree for its stated quick reason); CI runs it (.ci/run)
thesis-check: $(VENV)/.installed
	$(BIN)/python -m fricobs.thesis.agreement $(if $(QUICK),--quick) $(THESIS_OUT)

## experiments: virtual experiments of chapter 6 on the sampled-data loop, results/experiments/REPORT.md
.PHONY: experiments
experiments: $(VENV)/.installed
	@start=$$(date +%s); $(BIN)/python -m fricobs.studies.sampled --out results/experiments \
	&& echo "make experiments: $$(( $$(date +%s) - start )) s"

## further: the thesis's further research (section 6.2) as four studies, results/further/REPORT.md (docs/further.md)
.PHONY: further
further: $(VENV)/.installed
	@start=$$(date +%s); $(BIN)/python -m fricobs.studies.further --out results/further \
	&& echo "make further: $$(( $$(date +%s) - start )) s"

## adaptive: drifting friction and adaptive compensation as four questions, results/adaptive/REPORT.md (docs/adaptive.md)
.PHONY: adaptive
adaptive: $(VENV)/.installed
	@start=$$(date +%s); $(BIN)/python -m fricobs.studies.adaptive --out results/adaptive \
	&& echo "make adaptive: $$(( $$(date +%s) - start )) s"

## arm: the design rule for several joints as four questions, results/arm/REPORT.md (docs/arms.md); installs the
## optional extra fricobs[urdf] (pinocchio) for its six-axis URDF robot
.PHONY: arm
$(VENV)/.installed-urdf: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[urdf]'
	touch $@ $(VENV)/.installed
arm: $(VENV)/.installed-urdf
	@start=$$(date +%s); $(BIN)/python -m fricobs.studies.arm --out results/arm \
	&& echo "make arm: $$(( $$(date +%s) - start )) s"

## ci-sweeps: the sweeps of configs/ci/ as CI gates (docs/ci.md): each checks its sweep.expect rules (exit 4 when
## one is violated) and is compared with its committed baseline CSV (exit 4 when they differ); JUnit XML reports
## in results/ci/
CI_SWEEPS := thesis-conclusions
ci-sweeps: $(VENV)/.installed
	@for s in $(CI_SWEEPS); do \
	  $(FRICOBS) sweep configs/ci/$$s.yaml -o results/ci/$$s.h5 --junit results/ci/$$s-expect.xml || exit $$?; \
	  $(FRICOBS) compare results/ci/$$s.csv configs/ci/$$s-baseline.csv --junit results/ci/$$s-compare.xml || exit $$?; \
	done

clean:
	rm -rf results build dist src/*.egg-info .pytest_cache .ruff_cache
