# quadsmc: `make demo` and `make test` set everything up from nothing (Rust toolchain, Python 3, pip).
# Every target has a one-line description after `##`; `make help` lists them.
PY ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
STAMP := $(VENV)/.deps-stamp
CARGO ?= cargo

.DEFAULT_GOAL := help
.PHONY: help demo test test-rust test-python lint doc develop venv bench clean

help: ## List the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/^([a-z-]+):.*## (.*)/  make \1\t\2/' | expand -t 24

$(STAMP): python/requirements-dev.txt
	$(PY) -m venv $(VENV)
	$(VPY) -m pip install --upgrade pip >/dev/null
	$(VPY) -m pip install -r python/requirements-dev.txt
	touch $(STAMP)

venv: $(STAMP) ## Create .venv with the Python development and test dependencies

develop: $(STAMP) ## Build the Rust extension (release) into .venv with maturin
	VIRTUAL_ENV=$(abspath $(VENV)) $(VENV)/bin/maturin develop --release -m python/Cargo.toml

demo: ## The main job: the paper's Table 3 flown (4 controllers x 8 scenarios), metrics to out/metrics.json
	$(CARGO) run --release --example reproduce -- --json out/metrics.json

test: test-rust test-python ## Every Rust and Python test (what CI runs)

test-rust: ## Rust tests of every crate, doc tests included
	$(CARGO) test --workspace --exclude quadsmc-python

test-python: develop ## Python tests against the release extension
	$(VPY) -m pytest python/tests -q

lint: $(STAMP) ## rustfmt, clippy -D warnings, ruff, mypy
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings
	$(VENV)/bin/ruff check python
	$(VPY) -m mypy python/quadsmc --ignore-missing-imports

doc: ## Rust API docs with warnings denied (target/doc)
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --workspace --no-deps --exclude quadsmc-python

bench: ## Simulator throughput (steps per second), Rust
	$(CARGO) run --release --example bench

clean: ## Remove .venv and target/
	rm -rf $(VENV) target
