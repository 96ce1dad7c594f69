# hexpilot — the two commands a user needs: `make run` and `make test`.
SHELL := /bin/bash
CARGO ?= cargo
PYTHON ?= python3
VENV := tests_py/.venv
BIN := target/release/hexpilot

.PHONY: run build test test-rust test-py venv bench fmt lint ci clean

## Start the vehicle with the default parameters at the default home (Ctrl-C to stop).
run: build
	$(BIN) run

build:
	$(CARGO) build --release

## Build, run the Rust tests, create the Python venv from pinned requirements, run pytest.
test: build test-rust test-py

test-rust:
	$(CARGO) test --release

$(VENV)/.installed: tests_py/requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --disable-pip-version-check -r tests_py/requirements.txt
	touch $@

venv: $(VENV)/.installed

test-py: build venv
	HEXPILOT_BIN=$(abspath $(BIN)) $(VENV)/bin/python -m pytest -q tests_py

## Benchmarks (results go to docs/benchmarks.md by hand, with machine and date).
bench: build venv
	$(CARGO) bench
	HEXPILOT_BIN=$(abspath $(BIN)) $(VENV)/bin/python tests_py/bench/boot_time.py
	HEXPILOT_BIN=$(abspath $(BIN)) $(VENV)/bin/python tests_py/bench/flight_bench.py

## Soak/fuzz a real vehicle with 10^6 datagrams: heartbeat gaps, RSS, state, SIGTERM (one line).
fuzz: build venv
	HEXPILOT_BIN=$(abspath $(BIN)) $(VENV)/bin/python tests_py/fuzz/soak.py --count 1000000

fmt:
	$(CARGO) fmt --all

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --all-targets -- -D warnings
	$(CARGO) check --lib --no-default-features

## Exactly what CI runs.
ci:
	bash .ci/run

clean:
	$(CARGO) clean
	rm -rf $(VENV)
