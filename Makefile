# Every target bootstraps .venv itself, so `make test` and `make demo` work on a fresh clone.
SHELL := /bin/bash

# python3.12 from PATH, else a pyenv-installed 3.12 (pyenv's shim refuses when 3.12 is not global).
PYTHON312 ?= $(shell for p in python3.12 $(HOME)/.pyenv/versions/3.12*/bin/python3.12 /usr/local/bin/python3.12 /usr/bin/python3.12; do \
	  $$p -c 'import sys; assert sys.version_info[:2] == (3, 12)' 2>/dev/null && { echo $$p; break; }; done)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

MODELICA_SOURCES := $(shell find modelica -name '*.mo' -o -name 'package.order' 2>/dev/null)
COMPILER_SOURCES := $(shell find fmus -name '*.py' -o -name '*.c' -o -name '*.h' 2>/dev/null | grep -v '/build/')

.PHONY: setup fmus demo paper design test bench sweep hil hil-emulated clean

setup: $(STAMP)

# PYTHONWARNINGS=ignore: the build backend's advice about editable installs is noise on a first run.
$(STAMP): pyproject.toml
	@test -n "$(PYTHON312)" || { echo "error: python3.12 not found (needed by the modelica front end)"; exit 2; }
	test -x $(PY) || $(PYTHON312) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	PYTHONWARNINGS=ignore $(PY) -m pip install --quiet -e '.[dev,hil]'
	touch $@

# Incremental: fmus/build/.stamp is newer than every source, so a second run does nothing.
fmus: fmus/build/.stamp

fmus/build/.stamp: $(STAMP) $(MODELICA_SOURCES) $(COMPILER_SOURCES) fmus/exports.toml
	$(PY) -m fmus build-all --config fmus/exports.toml --out fmus/build
	touch $@

# The main study, quick: the paper's four experiments on the paper's bench, 5 seeds (about a minute).
demo: fmus
	$(PY) -m experiments.paper --quick --out experiments/out/paper-quick

# The full study (20 seeds, one-hour static records), the flight study (quick) and the three-axis
# study; each rewrites its generated section of docs/paper.md.
paper: fmus
	$(PY) -m experiments.paper --out experiments/out/paper --docs docs/paper.md
	$(PY) -m experiments.paper --quick --config flight --out experiments/out/paper-flight-quick --docs docs/paper.md
	$(PY) -m experiments.three_axis --out experiments/out/three-axis --docs docs/paper.md

# The loop design alone: margins, Bode and step plots.
design: fmus
	$(PY) -m experiments.design --out experiments/out/design

# A parameter sweep or Monte Carlo on a local dask cluster, or on SCHEDULER (README: Sweeps).
sweep: fmus
	@test -n "$(SWEEP)" || { echo "usage: make sweep SWEEP=experiments/sweeps/NAME.toml [WORKERS=n] [SCHEDULER=tcp://host:8786] [OUT=dir]"; \
	  echo "examples: $$(ls experiments/sweeps/*.toml | tr '\n' ' ')"; exit 2; }
	$(PY) -m experiments.sweep run $(SWEEP) $(if $(WORKERS),--workers $(WORKERS)) $(if $(SCHEDULER),--scheduler $(SCHEDULER)) $(if $(OUT),--out $(OUT))

test: fmus
	$(PY) -m pytest -q

bench: fmus
	$(PY) -m bench --out bench/out

# Hardware in the loop: the scenario with its platform FMU swapped for the device on PORT.
SCENARIO ?= experiments/scenarios/pitch_levelling.toml
SLAVE ?= platform
hil: fmus
	@test -n "$(PORT)" || { echo "usage: make hil PORT=/dev/ttyUSB0 [SCENARIO=...] [SLAVE=platform]"; exit 2; }
	$(PY) -m cosim run $(SCENARIO) --hil $(SLAVE)=$(PORT) --out experiments/out/hil/$(basename $(notdir $(SCENARIO)))

# The levelling scenario against the firmware emulator on a pty, at 1 kHz and 200 Hz (about 2 min).
hil-emulated: fmus
	$(PY) -m cosim.hil emulated --out bench/out/hil

clean:
	rm -rf fmus/build experiments/out bench/out
