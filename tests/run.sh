#!/usr/bin/env bash
# The test command (README Quick start, and what .ci/run calls): provisions the browser that the
# replay test renders with (Debian's chromium, when it is missing), then runs the test suite.
#   bash tests/run.sh              # the default suite
#   bash tests/run.sh --runslow    # also the long studies (marked slow)
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v chromium >/dev/null 2>&1; then
  sudo=""
  if [ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null 2>&1; then sudo="sudo"; fi
  if command -v apt-get >/dev/null 2>&1; then
    echo "tests/run.sh: installing Debian's chromium for the replay test (apt-get) ..."
    if ! { $sudo apt-get update -qq &&
      DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq chromium >/dev/null; }; then
      echo "tests/run.sh: could not install chromium; the replay tests will fail without it" >&2
    fi
  else
    echo "tests/run.sh: no apt-get here; install chromium yourself, the replay tests need it" >&2
  fi
fi

# One worker per core (pytest-xdist); a test file stays on one worker, so its module fixtures
# (the studies it checks) run once. Files go out in collection order, the longest first
# (tests/conftest.py: LONGEST_FILES), not in xdist's order of most tests first.
exec python -m pytest -q -n auto --dist loadfile --no-loadscope-reorder "$@"
