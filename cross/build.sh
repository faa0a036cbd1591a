#!/usr/bin/env bash
# Builds mocapd for aarch64-unknown-linux-gnu (Raspberry Pi 4/5 on a 64-bit
# OS, Jetson) on this x86-64 host: ${CARGO_TARGET_DIR:-target}/
# aarch64-unknown-linux-gnu/release/mocapd. Run cross/setup.sh first (the
# Rust target, the cross gcc and the target's headers). Extra arguments go to
# cargo (e.g. -j 2). The environment is in cross/env.sh: variables only, no
# .cargo/config.toml, so x86 builds are untouched.
set -euo pipefail
cd "$(dirname "$0")/.."
. cross/env.sh
echo "cross/build: cargo build --release --target $CROSS_TARGET $*"
cargo build --release --target "$CROSS_TARGET" "$@"
echo "cross/build: built $CROSS_BIN ($(du -h "$CROSS_BIN" | cut -f1), with the release profile's line tables; aarch64-linux-gnu-strip makes it smaller for a board)"
