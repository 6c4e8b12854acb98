#!/usr/bin/env bash
# The demo: a simulated IG1 (`imurt sim --pty`) as a separate process on a pseudo-terminal, streamed through the real
# driver path (termios transport, LPBUS handshake and parser, lock-free ring, real-time corrector) by `imurt stream`,
# corrected samples as EuRoC CSV on stdout, live statistics on stderr. Ctrl-C stops it.
# Environment: DURATION (seconds, default 10; 0 runs until interrupted), RATE (Hz, default 100),
# PROFILE (static|six-face|multi-pose|turntable, default multi-pose), CALIB (a calibration YAML, default identity),
# THREADS (1: the corrector on the driver thread; default 2), READ_PERIOD (ms between driver reads; default 0: each
# frame).
set -euo pipefail
cd "$(dirname "$0")/.."
./tools/setup-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target imurt >&2
imurt=./build/release/tools/imurt/imurt
dir=$(mktemp -d /tmp/imurt-demo.XXXXXX)
link="$dir/ig1"
"$imurt" sim --pty --link "$link" --rate "${RATE:-100}" --duration 0 --profile "${PROFILE:-multi-pose}" \
  --seed 1 >"$dir/sim.log" 2>&1 &
sim=$!
cleanup() { kill "$sim" 2>/dev/null || true; wait "$sim" 2>/dev/null || true; rm -rf "$dir"; }
trap cleanup EXIT
for _ in $(seq 100); do [[ -e $link ]] && break; sleep 0.05; done
[[ -e $link ]] || { echo "demo: the simulator did not come up:" >&2; cat "$dir/sim.log" >&2; exit 1; }
echo "demo: simulated IG1 on $(readlink "$link") (link $link); streaming for ${DURATION:-10} s" >&2
args=(stream --port "$link" --rate "${RATE:-100}" --duration "${DURATION:-10}" --csv -)
[[ -n ${CALIB:-} ]] && args+=(--calib "$CALIB")
[[ -n ${THREADS:-} ]] && args+=(--threads "$THREADS")
[[ -n ${READ_PERIOD:-} ]] && args+=(--read-period "$READ_PERIOD")
"$imurt" "${args[@]}"
