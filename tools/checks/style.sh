#!/usr/bin/env bash
# Style checks of the test command: clang-format (every C++ file of the repository) and clang-tidy (.clang-tidy's check
# set, over the project's own sources in driver/, calib/, firmware_sim/ and tools/: tests are formatted but not tidied).
# usage: tools/checks/style.sh [BUILD_DIR]   (BUILD_DIR holds compile_commands.json; default build/release)
# Exit status 1 names every file and line that breaks a rule.
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build/release}
fmt=clang-format-14
tidy=run-clang-tidy-14
for t in "$fmt" "$tidy" clang-tidy-14; do
  command -v "$t" >/dev/null || { echo "style: $t not found (tools/setup-deps.sh installs it)" >&2; exit 1; }
done
if [[ ! -f $build/compile_commands.json ]]; then
  echo "style: $build/compile_commands.json missing: configure first" >&2
  exit 1
fi

mapfile -t all < <(git ls-files '*.cpp' '*.hpp' '*.inl' '*.h')
echo "style: clang-format on ${#all[@]} files" >&2
"$fmt" --dry-run -Werror "${all[@]}"

# Translation units of the project (compile_commands also lists tests, benchmarks' own sources are project code).
mapfile -t tus < <(git ls-files 'driver/*.cpp' 'calib/*.cpp' 'firmware_sim/*.cpp' 'tools/*.cpp' | grep -v '/fuzz/')
echo "style: clang-tidy on ${#tus[@]} translation units ($(nproc) jobs)" >&2
log=$(mktemp)
trap 'rm -f "$log"' EXIT
if ! "$tidy" -quiet -clang-tidy-binary "$(command -v clang-tidy-14)" -p "$build" -j "$(nproc)" \
      "${tus[@]/#/$PWD/}" >"$log" 2>&1; then
  grep -E 'error:|warning:' "$log" | grep -v 'warnings generated' | sort -u >&2 || cat "$log" >&2
  echo "style: clang-tidy found problems (above)" >&2
  exit 1
fi
echo "style: clean" >&2
