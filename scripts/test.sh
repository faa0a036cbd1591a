#!/usr/bin/env bash
# The full test suite of mocapd: formatting, lints, unit and integration tests.
# Installs what it needs by itself (a Rust toolchain must be on the machine):
# scripts/setup.sh brings ONNX Runtime, the models and the test clips.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== scripts/setup.sh"
bash scripts/setup.sh

echo "== cargo fmt --check"
cargo fmt --check
echo "== cargo clippy --all-targets -- -D warnings"
cargo clippy --all-targets -- -D warnings
echo "== cargo test --release (the scene tests fit whole scenes; benches compile under clippy above)"
# No doctests: the crate has no doc examples, and an empty doctest run would
# be the last line of the output.
mkdir -p target
set +e
cargo test --release --no-fail-fast --lib --bins --tests 2>&1 | tee target/test-output.txt
status=${PIPESTATUS[0]}
set -e
echo "== bash cross/test.sh (aarch64 build under qemu against x86: check-config, fit, detect)"
set +e
bash cross/test.sh
cross=$?
set -e
# One closing line for the whole suite.
awk -v cross="$cross" '/^test result:/ { p += $4; f += $6 }
    END { printf "all tests: %d passed, %d failed; cross test (aarch64): %s\n", p, f, cross == 0 ? "passed" : "FAILED" }' target/test-output.txt
[ "$status" -eq 0 ] && [ "$cross" -eq 0 ]
