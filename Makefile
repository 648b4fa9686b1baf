# quadsmc: `make demo` and `make test` set everything up from nothing (Rust toolchain, Python 3, pip).
# Every target has a one-line description after `##`; `make help` lists them.
PY ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
# Two stamps: the demo's light set (python/requirements-demo.txt: no torch) and the full
# development set on top of it (python/requirements-dev.txt: RL stack, pytest, linters).
DEMO_STAMP := $(VENV)/.demo-stamp
STAMP := $(VENV)/.deps-stamp
CARGO ?= cargo
MATURIN = VIRTUAL_ENV=$(abspath $(VENV)) $(VENV)/bin/maturin develop --release -m python/Cargo.toml

.DEFAULT_GOAL := help
.PHONY: help demo test test-rust test-python lint doc docs wheel-smoke develop develop-demo venv bench bench-peers bench-scaling clean

help: ## List the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/^([a-z-]+):.*## (.*)/  make \1\t\2/' | expand -t 24

$(DEMO_STAMP): python/requirements-demo.txt
	$(PY) -m venv $(VENV)
	$(VPY) -m pip install --upgrade pip >/dev/null
	$(VPY) -m pip install -r python/requirements-demo.txt
	touch $(DEMO_STAMP)

$(STAMP): $(DEMO_STAMP) python/requirements-dev.txt python/requirements-docs.txt
	$(VPY) -m pip install -r python/requirements-dev.txt
	touch $(STAMP)

venv: $(STAMP) ## Create .venv with the Python development and test dependencies

develop: $(STAMP) ## Build the Rust extension (release) into .venv with maturin
	$(MATURIN)

develop-demo: $(DEMO_STAMP) ## The extension in the demo's light venv only (no torch)
	$(MATURIN)

demo: develop-demo ## The main job: the paper's comparison as out/report.md, out/results.json, out/fig/*.png
	$(VPY) -m quadsmc reproduce --out out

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

docs: doc develop ## API reference: the Rust docs and Sphinx over the Python docstrings (target/sphinx), warnings as errors
	$(VPY) -m sphinx -W --keep-going -q -E -b html docs/api target/sphinx
	@echo "Python API: target/sphinx/index.html; Rust API: target/doc/quadsmc_env/index.html"

# The wheel as users install it: a release build, a fresh venv with only the package's own
# dependencies (from PyPI), then scripts/smoke_wheel.py run outside the repository.
SMOKE := target/wheel-smoke
wheel-smoke: $(DEMO_STAMP) ## Build the wheel, install it into a fresh venv (no dev deps), run scripts/smoke_wheel.py
	rm -rf $(SMOKE)
	VIRTUAL_ENV=$(abspath $(VENV)) $(VENV)/bin/maturin build --release -q -m python/Cargo.toml --out $(SMOKE)/dist
	$(PY) -m venv $(SMOKE)/venv
	$(SMOKE)/venv/bin/python -m pip install -q $(SMOKE)/dist/quadsmc-*.whl
	cd $(SMOKE) && venv/bin/python $(abspath scripts/smoke_wheel.py)

bench: ## Simulator throughput (steps per second), Rust
	$(CARGO) run --release --example bench

bench-peers: develop ## quadsmc against RotorPy and PyFlyt in one run (installs them in .venv-peers/): out/peers.{json,md}
	$(VPY) -m quadsmc bench --peers --out out

bench-scaling: develop-demo ## Vector-env throughput against N, substeps, threads, workload: out/scaling.jsonl, out/scaling.png
	mkdir -p out
	$(CARGO) run --release --example vec_scaling > out/scaling.jsonl
	$(VPY) -m quadsmc.perf.scaling out/scaling.jsonl out/scaling.png

clean: ## Remove .venv and target/
	rm -rf $(VENV) target
