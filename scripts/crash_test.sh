#!/usr/bin/env bash
# The long crash test (issue 17): `build-repo --quick`, `oak add`, `ink synth` and `tink run`
# killed with SIGKILL at KILLS seeded random moments (default 100; the suite runs 10), each
# followed by the checks of a whole repository and a rerun that must equal an uninterrupted
# run (tests/cli/test_cli_crash.cpp). Needs the built tests: cmake --build build.
#   scripts/crash_test.sh [KILLS] [SEED]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OAKINK_CRASH_KILLS="${1:-100}" OAKINK_CRASH_SEED="${2:-1}" \
  "${OAKINK_BUILD:-$root/build}/tests/test_cli" --gtest_filter='CrashTest.KilledCommandsLeaveAWholeRepositoryAndRerunToTheSameResult'
