# RABBIT on ROS 2 — the two commands a newcomer needs are `make demo` and `make test`.
SHELL := /bin/bash
ROOT := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
ENV := . $(ROOT)/env.sh
PYTEST_ARGS ?=

.PHONY: build lint test test-unit test-graph demo bench clean distclean help

help:
	@echo "make build   - project venv (ROS 2 Jazzy wheels, Pinocchio, mcap) + colcon build"
	@echo "make test    - build if needed, lint (ruff, ruff.toml), then every test (unit + graph)"
	@echo "make lint    - ruff check of every Python file (what is checked: ruff.toml)"
	@echo "make demo    - build if needed, walk 100 steps in lockstep on the seed's 0.75 m/s gait, record, report"
	@echo "make bench   - benchmarks (plant, gait design, graph); prints figures, never fails on timing"

build:
	@$(ROOT)/tools/bootstrap.sh

lint: build
	@$(ENV) && cd $(ROOT) && ruff check && echo "lint: ruff check passed (ruff.toml)"

test: lint
	@$(ENV) && cd $(ROOT) && python -m pytest $(PYTEST_ARGS)

test-unit: build
	@$(ENV) && cd $(ROOT) && python -m pytest rabbit_ws/src $(PYTEST_ARGS)

test-graph: build
	@$(ENV) && cd $(ROOT) && python -m pytest tests $(PYTEST_ARGS)

demo: build
	@$(ENV) && cd $(ROOT) && mkdir -p out && \
	  rabbit walk --steps 100 --mode lockstep --record out/demo.mcap --summary out/demo_summary.json && \
	  rabbit replay out/demo.mcap --verify && \
	  rabbit report out/demo.mcap -o out/demo_report && \
	  echo "demo: recording out/demo.mcap, summary out/demo_summary.json, figures out/demo_report/"

bench: build
	@$(ENV) && cd $(ROOT) && mkdir -p out && python -m rabbit_sim_bridge.bench && \
	  python -m rabbit_control.control.bench && rabbit gait bench && rabbit bench --json out/bench.json

clean:
	rm -rf rabbit_ws/build rabbit_ws/install rabbit_ws/log out

distclean: clean
	rm -rf .venv .stamps
