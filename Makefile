# Entry points people remember. `make demo` and `make test` each set everything up first.
SHELL := /bin/bash
export UV_PYTHON_DOWNLOADS := never
export UV_PYTHON := python3.11
export PATH := $(CURDIR)/.tools/bin:$(PATH)
PY := uv run --frozen --no-sync python
# The services come from the one registry (services/core/src/bridgeinspect/core/registry.py).
SERVICES = $(shell $(PY) -m bridgeinspect.core.registry names)

.PHONY: setup test test-fast lint protos protos-check demo up down bench bench-faults train-detector train-segmenter

setup:
	@bash deploy/local/setup.sh

## The test command (README, .ci/run): contracts lint and breaking check, stale-code check, all tests.
test: setup
	@bash .ci/test.sh

lint:
	$(PY) -m ruff check .
	$(PY) -m mypy
	buf lint

## Regenerate Python code from proto/ (never edit proto/python/src by hand).
protos:
	$(PY) proto/generate.py

## Main job: bring the local stack up and run the pipeline on the built-in synthetic bridge.
demo: setup
	$(PY) deploy/local/stack.py demo

## Run the whole stack in the foreground until Ctrl-C.
up: setup
	$(PY) deploy/local/stack.py up $(if $(SECURE),--secure)

## Stop a stack started with `make up` from another terminal.
down:
	$(PY) deploy/local/stack.py down

## Train the detector's built-in model from scratch (hours on 2 cores; renders its data once, resumes from its
## last checkpoint): services/detector/README.md, "Built-in model".
train-detector: setup
	@bash services/detector/training/train_detector.sh

train-segmenter: setup
	@bash services/mapper/training/train_segmenter.sh

bench: setup
	@for s in $(SERVICES); do bash .ci/bench.sh $$s || exit 1; done

## Reliability figures (issue #22): the fault suite on the short pipeline and the load; last line one JSON object.
bench-faults: setup
	@bash .ci/bench.sh faults

bench-%: setup
	@bash .ci/bench.sh $*
