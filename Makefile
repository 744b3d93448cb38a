# The project's commands. `make demo` (the main job) and `make test` set up what they need.
SHELL := /bin/bash
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST

# LANE=compat (what `make test-compat` runs): Ubuntu 24.04's numerics, Python 3.12 with numpy
# 1.26.4 and scipy 1.11.4 (requirements/constraints-compat.txt) and the cp312 ROS wheels, in a venv,
# colcon build and install of its own. The default lane is Python 3.11 with the current pins.
LANE ?= main
ifeq ($(LANE),compat)
export VENV := .venv-compat
export TTI_PYTHON_VERSION := 3.12
export TTI_CONSTRAINTS_OVERRIDE := requirements/constraints-compat.txt
export TTI_BUILD := build/compat
export TTI_INSTALL := install-compat
export SETUP_LOG := build/setup-pip-compat.log
else
export VENV ?= .venv
endif
STAMPS := build/.stamps-$(LANE)

# Anything that changes what colcon installs (new modules need no rebuild: --symlink-install).
PKG_INPUTS := $(shell find src tti_msgs tti_ros tti_sensor_sim tti_estimator tti_bringup \
	\( -name package.xml -o -name setup.py -o -name setup.cfg -o -name CMakeLists.txt -o -name '*.msg' \
	   -o -path '*/config/*' -o -path '*/scenarios/*' -o -path '*/resource/*' -o -path '*/launch/*' \) -not -path '*/__pycache__/*' 2>/dev/null)

.PHONY: setup test test-compat test-all demo report eval-thesis bench clean

setup: $(STAMPS)/built

$(STAMPS)/venv: requirements/constraints.txt requirements/constraints-compat.txt requirements/ros.txt requirements/project.txt \
		scripts/setup.sh scripts/fix_ros_wheels.py
	@mkdir -p $(STAMPS)
	@scripts/setup.sh
	@touch $@

$(STAMPS)/built: $(STAMPS)/venv $(PKG_INPUTS) scripts/build.sh
	@scripts/build.sh
	@touch $@

## test: the suite CI runs (unit, statistical cut, node, bag and replay tests), in TEST_WORKERS
## processes (pytest-xdist; each has a ROS_DOMAIN_ID of its own: tests/conftest.py); it ends with
## the 15 slowest tests, where the suite's time goes
TEST_WORKERS ?= 2
test: setup
	@scripts/run.sh python -m pytest -q -n $(TEST_WORKERS) -m "not slow" --durations=15 $(PYTEST_ARGS)

## test-compat: the same suite on the compat lane (Python 3.12, numpy 1.26.4, scipy 1.11.4); CI runs both
test-compat:
	@$(MAKE) --no-print-directory test LANE=compat

## test-all: everything, the long statistical and soak tests included
test-all: setup
	@scripts/run.sh python -m pytest -q $(PYTEST_ARGS)

## demo: the main job, a simulated engagement through every node (DEMO_ARGS="--fast" etc.)
demo: setup
	@scripts/run.sh ros2 run tti_bringup demo $(DEMO_ARGS)

## report: docs/results/ from the campaigns, 2 workers, checkpointed in build/eval/SET: the thesis set
## (the full one if `make eval-thesis` has run, else thesis-small), thesis-small with the joint
## estimator, and offgrid
# thesis-small and offgrid run again when their results are older than the sources their numbers
# come from (the checkpoint then reuses every chunk computed by the same code: runner.code_digest).
# The full thesis set (92 min on 2 cores) is only run by `make eval-thesis`, never as a side effect:
# its results are reported as they are. EVAL_THESIS_SET=NAME picks the thesis stand-in.
EVAL_DIR := build/eval
EVAL_THESIS_SET ?= $(if $(wildcard $(EVAL_DIR)/thesis/results.csv),thesis,thesis-small)
EVAL_WORKERS ?= 2
EVAL_ESTIMATORS ?= pm-thesis,pm-poisson,cf-thesis,cf-profile,joint,joint-cont-exact
EVAL_SOURCES := $(filter-out $(addprefix src/tti_core/evaluation/,cli.py figures.py report.py results.py), \
	$(shell find src/tti_core -name '*.py' -not -path '*/__pycache__/*'))

report: setup $(EVAL_DIR)/thesis-small/results.csv $(EVAL_DIR)/offgrid/results.csv \
		| $(EVAL_DIR)/$(EVAL_THESIS_SET)/results.csv
	@scripts/run.sh tti-eval report --thesis $(EVAL_DIR)/$(EVAL_THESIS_SET) --offgrid $(EVAL_DIR)/offgrid \
		--joint $(EVAL_DIR)/thesis-small --bench bench/results/eval.json --out docs/results

## eval-thesis: the whole 24,300-case thesis set, the four thesis-study estimators (checkpointed)
eval-thesis: setup
	@scripts/run.sh tti-eval run --set thesis --workers $(EVAL_WORKERS) --checkpoint --no-progress \
		--out $(EVAL_DIR)/thesis

$(EVAL_DIR)/thesis/results.csv:
	$(error no full thesis campaign in $(EVAL_DIR)/thesis: run `make eval-thesis` first)

$(EVAL_DIR)/%/results.csv: $(EVAL_SOURCES) | setup
	@scripts/run.sh tti-eval run --set $* --estimators $(EVAL_ESTIMATORS) --workers $(EVAL_WORKERS) --checkpoint \
		--no-progress --out $(EVAL_DIR)/$*

## bench: the latency, throughput and memory benchmarks; each writes bench/results/NAME.json
## (kernel generation, bench_tables.py, and the campaign cost, bench_eval.py, are run by hand)
BENCHES ?= bench_render bench_aoa_rings bench_param_match bench_curve_fit bench_joint_tracker bench_pipeline
bench: setup
	@for b in $(BENCHES); do echo "== $$b"; scripts/run.sh python bench/$$b.py || exit 1; done

clean:
	rm -rf build install install-compat log
