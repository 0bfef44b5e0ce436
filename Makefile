# springsat's two commands: `make demo` runs the main job, `make test` runs every check.
# Both work from a fresh clone; they install what they need themselves.

SHELL := /bin/bash
CARGO ?= cargo

.PHONY: demo test rust-checks rust-tests python-tests

demo:
	$(CARGO) run --release -p springsat --example paper_table

test: rust-checks rust-tests python-tests

rust-checks:
	$(CARGO) fmt --all --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --workspace --no-deps

rust-tests:
	$(CARGO) test --workspace

python-tests:
	@if [ -x scripts/test-python.sh ]; then scripts/test-python.sh; else echo "no Python package yet"; fi
