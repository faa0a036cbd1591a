#!/usr/bin/env bash
# The full test suite of mocapd: formatting, lints, unit and integration tests.
# Installs what it needs by itself (a Rust toolchain must be on the machine).
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo fmt --check"
cargo fmt --check
echo "== cargo clippy --all-targets -- -D warnings"
cargo clippy --all-targets -- -D warnings
echo "== cargo test --release (the scene tests fit whole scenes; benches compile under clippy above)"
cargo test --release
