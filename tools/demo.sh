#!/usr/bin/env bash
# The demo: a simulated IG1 on a pseudo-terminal, streamed through the real driver path (termios transport,
# LPBUS parser, ring, real-time corrector) to corrected samples as EuRoC CSV on stdout. Ctrl-C stops it.
# DURATION (seconds, default 10; 0 runs until interrupted) and RATE (Hz, default 100) may be set in the environment.
set -euo pipefail
cd "$(dirname "$0")/.."
./tools/setup-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target imurt >&2
exec ./build/release/tools/imurt/imurt demo --rate "${RATE:-100}" --duration "${DURATION:-10}"
