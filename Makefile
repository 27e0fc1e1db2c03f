# The kit's commands. Every target creates the virtual environment itself.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
INSTALLED := $(VENV)/.installed

# The case `make run` draws: CASE=..., else the course-like public case, else the course's first stage.
CASE ?= $(firstword $(wildcard testcases/public/square_room) $(wildcard testcases/public/*) $(wildcard ../shared/dd2410/txt/stage_1.txt))
MAPPING ?= mapping_assignment/mapping.py
# make run SCANS=37: only the case's first 37 scans. CASE may be a public case's name (CASE=square_room).
SCANS ?=
# make run BAG=1: also a ROS 2 bag of the run in maps/<case>/run/ (BAG=path: there; a path ending in .bag: ROS 1);
# SAVE_MAP=1: also nav2 map files maps/<case>/map.yaml + map.pgm and map_inflated.* (SAVE_MAP=prefix: there).
BAG ?=
SAVE_MAP ?=
# --option when the variable is 1, --option VALUE for any other value, nothing when it is empty.
ros_option = $(if $(2),$(1)$(if $(filter 1,$(2)),, $(2)))
# make grade: the submission(s) to grade, and any extra grader options
# (e.g. GRADE_FLAGS="--reveal-hidden --out grades --gradebook grades/gradebook.csv").
SUB ?=
GRADE_FLAGS ?=
# make student-kit RAYTRACE=stub: students write raytrace too.
RAYTRACE ?= given
# make student-kit HINTS=full: mapping.py's docstrings explain the task step by step (every formula of the E
# level); course: the course's own wording and only the rules that cell-exact grading needs.
HINTS ?= course

.PHONY: setup run test test-fast grade audit check lint typecheck testcases student-kit gradescope kattis kattis-check bench clean

setup: $(INSTALLED)

# The tested versions: constraints.txt pins every package the venv gets. Another Python in its own venv:
# make setup PYTHON=python3.10 VENV=.venv/py310 (any target takes the two).
$(INSTALLED): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e '.[dev]'
	touch $@

run: $(INSTALLED)
	@if [ -z "$(CASE)" ]; then echo "make run: no case found; give one: make run CASE=path/to/case"; exit 2; fi
	$(PY) -m mapping_assignment $(CASE) --mapping $(MAPPING) $(if $(SCANS),--scans $(SCANS)) $(call ros_option,--bag,$(BAG)) $(call ros_option,--save-map,$(SAVE_MAP))

# Students: grade mapping_assignment/mapping.py (or MAPPING=...) on the public cases, or on CASE=... alone.
test: $(INSTALLED)
	$(PY) -m mapkit.grader grade $(MAPPING) $(if $(filter command line environment,$(origin CASE)),--cases $(CASE),--suite public)

# Staff: grade one submission or a class on every case, by the course's rule: the CPU limit of the whole
# case, with no limit on one scan (make test stops a scan after a few seconds and says where its code was).
grade: $(INSTALLED)
	@if [ -z "$(SUB)" ]; then echo "make grade: give SUB=path/to/submission(s)"; exit 2; fi
	$(PY) -m mapkit.grader grade $(SUB) --suite all --scan-limit 0 $(GRADE_FLAGS)

# Staff: grade the catalogue of known mistakes on the cases (AUDIT_FLAGS="--cases DIR ..." for another set);
# audit/audit.md holds the matrix. Exit 1 when a mistake gets through.
AUDIT_FLAGS ?=
audit: $(INSTALLED)
	$(PY) -m mapkit.grader audit $(AUDIT_FLAGS)

# Regenerate testcases/ from the simulator and the reference (byte-identical on rerun).
testcases: $(INSTALLED)
	$(PY) -m scripts.make_testcases --out testcases

# Staff: next term's hidden cases from procedural worlds, added until the audit catches the whole catalogue
# (make new-term SEED=2027; the same seed gives the same set). Writes $(OUT)/hidden, new_term.json and
# audit.md; install by replacing testcases/hidden with $(OUT)/hidden. NEW_TERM_FLAGS="--min-cases 6 ..." adds options.
SEED ?=
OUT ?= dist/new_term
NEW_TERM_FLAGS ?=
.PHONY: new-term case
new-term: $(INSTALLED)
	@if [ -z "$(SEED)" ]; then echo "make new-term: give SEED=number (the same seed makes the same set)"; exit 2; fi
	$(PY) -m scripts.new_term --seed $(SEED) --out $(OUT) $(NEW_TERM_FLAGS)

# Staff: one case from a world file: make case CASE_WORLD=lab.json CASE_NAME=lab_tour [CASE_SUITE=hidden]
# CASE_FLAGS="--resolution 0.05 --size 200x160 --origin=-4,-3 --radius 4 --laser rear --seed 7".
CASE_WORLD ?=
CASE_NAME ?=
CASE_SUITE ?= hidden
CASE_FLAGS ?=
case: $(INSTALLED)
	@if [ -z "$(CASE_WORLD)" ] || [ -z "$(CASE_NAME)" ]; then echo "make case: give CASE_WORLD=world.json and CASE_NAME=name"; exit 2; fi
	$(PY) -m scripts.make_case $(CASE_WORLD) --suite $(CASE_SUITE) --name $(CASE_NAME) $(CASE_FLAGS)

# The zip students get: dist/mapping_assignment_kit.zip (RAYTRACE=stub:
# dist/mapping_assignment_kit_raytrace_stub.zip; HINTS=full: _full_hints before .zip). No reference, no hidden
# case, and with RAYTRACE=stub no function that works as a raytrace.
student-kit: $(INSTALLED)
	$(PY) -m mapkit.student_kit.build --raytrace $(RAYTRACE) --hints $(HINTS)

# The Gradescope autograder: setup.sh, run_autograder, grader, kit, cases; no reference solution.
gradescope: $(INSTALLED)
	$(PY) -m mapkit.gradescope.build --out dist/gradescope_autograder.zip

# The Kattis problem package dist/kattis/mapping/ (and dist/kattis/languages.yaml, to check it here).
kattis: $(INSTALLED)
	$(PY) -m mapkit.shipping.kattis_build --out dist/kattis/mapping

# Check it with problemtools' verifyproblem, every submission (a few minutes); add "statement" where LaTeX is installed.
kattis-check: kattis
	$(PY) -m problemtools.verifyproblem -j 2 dist/kattis/mapping -p config data validators graders submissions

# Benchmarks (10-12 minutes on 2 cores, longer under load): one table of medians, written to bench/results.md.
bench: $(INSTALLED)
	$(PY) -m bench.run --out bench/results.md

lint: $(INSTALLED)
	$(PY) -m ruff check .

# mypy: strict on mapkit and mapping_assignment, looser on scripts and bench; [tool.mypy] lists what it checks.
typecheck: $(INSTALLED)
	$(PY) -m mypy

check: lint typecheck
	$(PY) -m ruff format --check .
	$(PY) -m pytest -n 2 --dist loadfile

# The tests without the slow ones (kit builds, whole cases graded, sandboxes that wait out limits): under a minute.
# .ci/run runs it on Python 3.10 too.
.PHONY: test-fast
test-fast: $(INSTALLED)
	$(PY) -m pytest -n 2 --dist loadfile -m "not slow"

clean:
	rm -rf $(VENV) build dist *.egg-info .pytest_cache .ruff_cache
