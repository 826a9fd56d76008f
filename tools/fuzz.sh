#!/usr/bin/env bash
# Runs one libFuzzer target under ASan and UBSan for SECONDS, starting from its seed corpus.
#   tools/fuzz.sh TARGET SECONDS [BUILD_DIR]     TARGET: packet, control, transfer_function, volume_loaders
# Builds BUILD_DIR (default build-fuzz) with Debian's clang-14 (packages clang-14, libfuzzer-14-dev),
# -DTILECAST_FUZZ=ON -DTILECAST_SANITIZE=address,undefined, outside the default build. New inputs
# go to BUILD_DIR/corpus/TARGET (the checked-in seeds stay as they are); a crash leaves its input
# in BUILD_DIR/findings/TARGET. The last line says how many inputs ran and whether any failed, the
# figures docs/RELIABILITY.md records.
set -euo pipefail
target=${1:?usage: tools/fuzz.sh TARGET SECONDS [BUILD_DIR]}
seconds=${2:?usage: tools/fuzz.sh TARGET SECONDS [BUILD_DIR]}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${3:-$root/build-fuzz}
case $target in packet|control|transfer_function|volume_loaders) ;; *) echo "fuzz.sh: unknown target '$target'" >&2; exit 2 ;; esac

if [ ! -f "$build/CMakeCache.txt" ]; then
  CXX=clang++-14 cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DTILECAST_FUZZ=ON -DTILECAST_SANITIZE=address,undefined -DTILECAST_BUILD_BENCHMARKS=OFF
fi
cmake --build "$build" --target "tilecast_fuzz_$target"

corpus=$build/corpus/$target findings=$build/findings/$target
mkdir -p "$corpus" "$findings"
cp -n "$root/tests/fuzz/corpus/$target/"* "$corpus/"
# The loaders reach OpenImageIO, whose one known leak (tests/sanitizers/lsan.supp says which and
# why) is matched only with the slow unwinder for allocations.
unwind=""
[ "$target" = volume_loaders ] && unwind=":fast_unwind_on_malloc=0"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1$unwind}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$root/tests/sanitizers/lsan.supp:print_suppressions=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-suppressions=$root/tests/sanitizers/ubsan.supp:print_stacktrace=1:halt_on_error=1}
log=$build/fuzz-$target.log
set +e
"$build/tests/fuzz/tilecast_fuzz_$target" "$corpus" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 -malloc_limit_mb=1024 \
  -timeout=10 -artifact_prefix="$findings/" -print_final_stats=1 2>&1 | tee "$log" | grep -E "^#[0-9]+.*(pulse|DONE|NEW)" | tail -3
rc=${PIPESTATUS[0]}
set -e
runs=$(grep -oE "stat::number_of_executed_units: *[0-9]+" "$log" | grep -oE "[0-9]+$" || echo "?")
crashes=$(find "$findings" -type f | wc -l)
echo "fuzz $target: $runs executions in ${seconds}s, exit $rc, $crashes finding(s) in $findings"
[ "$rc" -eq 0 ] && [ "$crashes" -eq 0 ]
