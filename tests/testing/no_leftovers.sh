#!/bin/bash
# Tests remove what they write: a passing test's testing::temp_dir() and the process folders
# are gone when the program ends (a full suite used to leave gigabytes in /tmp and filled a
# small disk). Runs a few tests of test_repo with TMPDIR set to a fresh folder, which must be
# empty afterwards.
# Usage: no_leftovers.sh TEST_REPO_BINARY
set -u
bin=$1
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
if ! TMPDIR=$T "$bin" --gtest_filter='Store.CreatesAVersionedWalRepository:Store.RoundTripsObjectsPartsAndProvenance' >"$T.log" 2>&1; then
  cat "$T.log"; rm -f "$T.log"
  echo "FAIL: the tests themselves failed"; exit 1
fi
grep -q "2 tests" "$T.log" || { cat "$T.log"; rm -f "$T.log"; echo "FAIL: the two tests did not run"; exit 1; }
rm -f "$T.log"
left=$(find "$T" -mindepth 1 | head -20)
if [ -n "$left" ]; then
  echo "FAIL: the tests left files behind in \$TMPDIR:"; echo "$left"; exit 1
fi
echo "ok: nothing left in \$TMPDIR"
