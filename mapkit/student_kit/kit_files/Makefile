# The kit's commands: make setup, make run, make test (see README.md).
#
# make run and make test set up the virtual environment first: VENV (default
# .venv), created with $(PYTHON) -m venv if it does not exist, and numpy and
# Pillow installed into it (requirements.txt) unless it already has them.
# So VENV=path/to/venv uses an environment you already have as it is.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
CASE ?= testcases/public/{{run_case}}
MAPPING ?= mapping_assignment/mapping.py
# make run SCANS=37: only the case's first 37 scans; CASE=square_room: a public case by its name.
SCANS ?=
# make test FEEDBACK=feedback: pictures of every failing case in feedback/
FEEDBACK ?=

.PHONY: setup run test test-noise clean

setup:
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	@$(PY) -c 'import sys; sys.exit(sys.version_info < (3, 10))' || \
		{ echo "$(PY) is Python < 3.10; the kit needs 3.10 or newer: make setup PYTHON=python3.12"; exit 2; }
	@$(PY) -c 'import numpy, PIL' 2>/dev/null || { \
		echo "installing numpy and Pillow into $(VENV)"; \
		$(PY) -m pip install --quiet --upgrade pip && $(PY) -m pip install --quiet -r requirements.txt; }

run: setup
	$(PY) -m mapping_assignment $(CASE) --mapping $(MAPPING) $(if $(SCANS),--scans $(SCANS))

# make test CASE=square_room (or a path): that case alone; without CASE, every public case.
test: setup
	$(PY) -m mapkit.grader grade $(MAPPING) $(if $(filter command line environment,$(origin CASE)),--cases $(CASE),--suite public) --testcases testcases $(if $(FEEDBACK),--feedback $(FEEDBACK))
@@if raytrace=stub
	$(PY) -m mapping_assignment.raytrace_check --mapping $(MAPPING)
@@end
	@grep -q "class CountingMapping" $(MAPPING) && echo "the noise level (optional, its own points): make test-noise grades your CountingMapping" || true

# The noise level (optional): your CountingMapping on the noisy public cases, scored against their truth.
test-noise: setup
	$(PY) -m mapkit.grader grade $(MAPPING) --suite noise --testcases testcases $(if $(FEEDBACK),--feedback $(FEEDBACK))

clean:
	rm -rf .venv maps feedback
