#!/usr/bin/env bash
# The README's test command and .ci/run's must be the same line, and the README must keep its
# main-job command. Usage: readme_test.sh REPO_ROOT
set -u
root=$1
ci=$(sed -n "s/^readonly TEST_COMMAND='\(.*\)'$/\1/p" "$root/.ci/run")
[ -n "$ci" ] || { echo "FAIL: no TEST_COMMAND in .ci/run"; exit 1; }
grep -qxF -- "$ci" "$root/README.md" || { echo "FAIL: README.md lacks the CI test command: $ci"; exit 1; }
grep -qE '^bash tools/install-deps.sh && .*tilecast serve phantom:' "$root/README.md" ||
  { echo "FAIL: README.md lacks the main-job command"; exit 1; }
echo "readme: ok"
