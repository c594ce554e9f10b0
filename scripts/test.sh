#!/usr/bin/env bash
# Installs ditsmpc with its test extra and runs every test: Rust (cargo test, clippy) and Python
# (stub check, pytest). Fails if any step fails or if no test ran.
set -euo pipefail
cd "$(dirname "$0")/.."

python -m pip install --quiet --upgrade pip
python -m pip install --quiet ".[test,docs]"

# `capi`: the C interface's tests (tests/capi.rs) run too; the feature adds no dependency.
cargo test --all-targets --features capi 2>&1 | tee /tmp/ditsmpc-cargo-test.log
grep -qE "test result: ok\. [1-9][0-9]* passed" /tmp/ditsmpc-cargo-test.log || { echo "cargo test ran no test"; exit 1; }
# The doc comments' code blocks (`--all-targets` leaves doctests out): an indented formula
# that is not fenced as `text` would be compiled as Rust and fail here.
cargo test --doc --features capi
cargo clippy --all-targets --all-features -- -D warnings

# The C interface: the header is current (cbindgen), the C, C++ and CMake examples reproduce
# Python's torques within 1e-12, the real-time loop runs in its short mode.
bash scripts/c_examples.sh

# The documentation site in strict mode (a warning, a broken link or reference fails it), its
# tutorials executed on the installed package and the C library built just above; then
# tests/test_docs.py opens it in headless Chromium (Debian's package, installed when missing).
if ! command -v chromium >/dev/null 2>&1; then
    echo "chromium not found: installing it with apt-get"
    apt-get install -y -qq chromium >/dev/null 2>&1 || { apt-get update -qq && apt-get install -y -qq chromium >/dev/null; }
fi
docs_start=$(date +%s)
NO_MKDOCS_2_WARNING=1 python -m mkdocs build --strict --site-dir build/docs-site
export DITSMPC_SITE="$PWD/build/docs-site"
echo "docs: site built in $(( $(date +%s) - docs_start )) s"

# The stub must match the binary. Run from outside the source tree so the installed package is used.
(cd /tmp && python -m mypy.stubtest ditsmpc._core)

# pytest exits 5 when it collected nothing: that is a failure here too.
(cd /tmp && python -m pytest "$OLDPWD/tests" -p no:cacheprovider -q)
