#!/usr/bin/env bash
# The soak (issue 9): 100,000 frames through `mocapd run` on a y4m:- feed
# with MQTT and UART on, the broker killed and restarted 5 times, the UART
# pty removed and restored 3 times, a damaged frame every 1000 and SIGHUP
# every 3 minutes; RSS sampled every 10 s. About 45 minutes on 2 cores.
# Not part of the test suite. Arguments go to scripts/soak.py
# (e.g. --frames 3000 --hup-every 20 for a quick look); the report is
# written to target/soak/report.md.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo build --release --quiet
exec .venv/bin/python scripts/soak.py "$@"
