#!/usr/bin/env bash
# The README's test command and .ci/run's must be the same line, and the README must keep its
# main-job command, whose last step (`tilecast demo`) must come to an end by itself when given
# --frames, so neither this test nor CI can hang on it.
# Usage: readme_test.sh REPO_ROOT TILECAST_BINARY WORK_DIR
set -u
root=$1 tc=$2 work=$3
ci=$(sed -n "s/^readonly TEST_COMMAND='\(.*\)'$/\1/p" "$root/.ci/run")
[ -n "$ci" ] || { echo "FAIL: no TEST_COMMAND in .ci/run"; exit 1; }
grep -qxF -- "$ci" "$root/README.md" || { echo "FAIL: README.md lacks the CI test command: $ci"; exit 1; }
main=$(grep -E '^bash tools/install-deps.sh && .* build/tools/tilecast/tilecast demo' "$root/README.md" | head -n 1)
[ -n "$main" ] || { echo "FAIL: README.md lacks the main-job command (... && build/tools/tilecast/tilecast demo)"; exit 1; }
# Its last step, with the built binary, headless (no display needed) and on a free port.
args=${main##*tilecast demo}
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
# shellcheck disable=SC2086 # the README's own arguments, split as the shell would
out=$(timeout 120 "$tc" demo $args --headless --frames 2 --bind tcp://127.0.0.1:0 --size 64x64 --out demo-frames 2>&1) ||
  { echo "FAIL: the main job's last step did not end by itself with --frames 2: $out"; exit 1; }
[ -s demo-frames/frame-az030.png ] || { echo "FAIL: the demo saved no second frame: $out"; exit 1; }
echo "readme: ok"
