# quadsmc: `make demo` and `make test` set everything up from nothing (Rust toolchain, Python 3, pip).
PY ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
STAMP := $(VENV)/.deps-stamp
CARGO ?= cargo

.PHONY: demo test test-rust test-python lint develop venv bench clean

$(STAMP): python/requirements-dev.txt
	$(PY) -m venv $(VENV)
	$(VPY) -m pip install --upgrade pip >/dev/null
	$(VPY) -m pip install -r python/requirements-dev.txt
	touch $(STAMP)

venv: $(STAMP)

## Build the Rust extension into the venv (release: the env is benchmarked through it).
develop: $(STAMP)
	VIRTUAL_ENV=$(abspath $(VENV)) $(VENV)/bin/maturin develop --release -m python/Cargo.toml

## The main job: the paper's Table 3 flown (4 controllers x 8 scenarios), beside the paper's
## values and MODEL.md's independent check; every metric to out/metrics.json.
demo:
	$(CARGO) run --release --example reproduce -- --json out/metrics.json

test: test-rust test-python

test-rust:
	$(CARGO) test --workspace --exclude quadsmc-python

test-python: develop
	$(VPY) -m pytest python/tests -q

lint: $(STAMP)
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings
	$(VENV)/bin/ruff check python
	$(VPY) -m mypy python/quadsmc --ignore-missing-imports

bench:
	$(CARGO) run --release --example bench


clean:
	rm -rf $(VENV) target
