#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer, for developers and
# users (CI keeps its command): configures build-asan/ with -DOAKINK_SANITIZE=address,undefined
# (gcc, RelWithDebInfo), builds everything and runs ctest there. Extra arguments go to ctest,
# e.g. scripts/sanitize.sh -R Store.
# - A sanitizer report fails the test that caused it (halt_on_error: UBSan's checks abort).
# - LeakSanitizer reports leaks of oakink's code; libtorch's and OpenBLAS's process-lifetime
#   allocations are suppressed by name (scripts/lsan.supp).
# - The Python module is not built here: an instrumented extension needs the sanitizer
#   runtime preloaded into Python, which is not instrumented (run pytest against the normal
#   build instead).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${OAKINK_SANITIZE_BUILD:-$root/build-asan}"
cmake -S "$root" -B "$build" -G Ninja -DOAKINK_SANITIZE=address,undefined -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DOAKINK_BUILD_PYTHON=OFF >/dev/null
cmake --build "$build" -- -j2
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$root/scripts/lsan.supp:print_suppressions=0"
ctest --test-dir "$build" --output-on-failure -j2 "$@"
