#!/usr/bin/env bash
# The test command: builds and runs the whole suite (unit, replay, hil, external tiers) in release and under
# ASan+UBSan, the VM tier (usbserial, can) and the 2-minute soak in release, a short libFuzzer run of each fuzz
# target, the threaded tests
# under TSan, and the style checks
# (clang-format, clang-tidy: tools/checks/style.sh).
# Exit status is non-zero when anything fails.
set -euo pipefail
cd "$(dirname "$0")/.."
./tools/setup-deps.sh
jobs=$(nproc)
tiers='unit|replay|hil|external'
run() {  # run PRESET LABEL-REGEX [TARGET]
  local preset=$1 labels=$2 target=${3:-all}
  echo "=== [$preset] configure + build ($target)" >&2
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" -j "$jobs" --target "$target"
  echo "=== [$preset] ctest -L '$labels'" >&2
  ctest --preset "$preset" -L "$labels" -j "$jobs"
}
run release "$tiers"
# The VM tier (tests/vm: Debian's kernel under qemu, one boot per test binary): the real USB-serial path, SocketCAN.
echo "=== [release] ctest -L 'usbserial|can' (VM)" >&2
ctest --preset release -L 'usbserial|can' -j "$jobs"
echo "=== style: clang-format + clang-tidy (.clang-tidy)" >&2
./tools/checks/style.sh build/release
# The 2-minute soak (label soak: 500 Hz with faults, RSS, counters, clock rate; release only, never under ASan)
echo "=== [release] ctest -L soak" >&2
ctest --preset release -L soak
# Accuracy (label accuracy: 50 seeded simulator runs per protocol, two threads each; release only, never under ASan)
echo "=== [release] ctest -L accuracy" >&2
ctest --preset release -L accuracy
run asan "$tiers"
# libFuzzer targets (tests/fuzz): a short run of each from its committed seeds (docs/reliability.md)
echo "=== [fuzz] libFuzzer targets" >&2
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz -j "$jobs" --target fuzz_targets
ctest --preset fuzz -L fuzz -j "$jobs"
run tsan threaded threaded_tests  # only the threaded tests are built and run under TSan
echo "all test passes green"
