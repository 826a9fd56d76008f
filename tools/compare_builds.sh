#!/usr/bin/env bash
# Renders one matrix of images with two builds of Tilecast and checks that they are bit-identical:
# every blend mode, preset, scheduler, layout, refinement, voxel type and the reference renderer.
# Meant for changes that must not change a pixel (restructuring, refactoring); not part of the
# default test run, since it builds a second tree.
#
#   tools/compare_builds.sh [BASE_REV] [NEW_BUILD_DIR]
#
# BASE_REV (default HEAD~1) is checked out into a temporary worktree and built once (cached under
# NEW_BUILD_DIR/compare-base/<sha>); NEW_BUILD_DIR (default build) holds the tree's own build.
# Exits 0 when every image matches pixel for pixel, 1 otherwise (listing the ones that differ).
set -euo pipefail

top=$(git rev-parse --show-toplevel)
base_rev=${1:-HEAD~1}
new_build=$(realpath "${2:-$top/build}")
base_sha=$(git -C "$top" rev-parse "$base_rev")
base_dir="$new_build/compare-base/$base_sha"
data=${TILECAST_DATA:-$top/../shared/data}

build_base() {
  if [ -x "$base_dir/build/tools/tilecast/tilecast" ]; then return; fi
  echo "compare: building $base_rev ($base_sha) in $base_dir"
  rm -rf "$base_dir" && mkdir -p "$base_dir"
  git -C "$top" worktree add --detach "$base_dir/src" "$base_sha" >/dev/null
  cmake -S "$base_dir/src" -B "$base_dir/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DTILECAST_BUILD_TESTS=OFF -DTILECAST_BUILD_BENCHMARKS=OFF >/dev/null
  cmake --build "$base_dir/build" -j2 --target tilecast_cli >/dev/null
  git -C "$top" worktree remove --force "$base_dir/src"
}
build_base

old_tc="$base_dir/build/tools/tilecast/tilecast"
new_tc="$new_build/tools/tilecast/tilecast"
[ -x "$new_tc" ] || { echo "compare: no tilecast in $new_build"; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Inputs of every voxel type: i16 (Shepp–Logan), f32 (sphere), u8 and u16 (converted), and the
# real volumes when they are present.
"$new_tc" phantom shepp-logan --size 96 -o "$work/sl.nrrd" >/dev/null
"$new_tc" convert "$work/sl.nrrd" "$work/sl_u8.nrrd" --type u8 --rescale >/dev/null
"$new_tc" convert "$work/sl.nrrd" "$work/sl_u16.nrrd" --type u16 --rescale >/dev/null
inputs=("$work/sl.nrrd" "$work/sl_u8.nrrd" "$work/sl_u16.nrrd" "phantom:sphere:48")
head_nhdr="$data/ct-head/CThead_256x256x113_int16_BE.raw.nhdr"
hn_dose="$data/hn-ct-dose/dose_Gy_128x128x128_float32.raw.nhdr"
[ -f "$head_nhdr" ] && inputs+=("$head_nhdr") || echo "compare: $head_nhdr absent, skipped"
[ -f "$hn_dose" ] && inputs+=("$hn_dose") || echo "compare: $hn_dose absent, skipped"

cases=()
add() { cases+=("$*"); }
for in in "${inputs[@]}"; do
  for tf in ct-bone ct-skin ct-soft-tissue ct-glass mri grayscale; do
    add "$in --tf $tf --size 72x56"
  done
  add "$in --tf ct-bone --shade off --size 72x56"
  add "$in --tf ct-bone --preintegrate on --size 72x56"
  add "$in --tf ct-glass --preintegrate on --skip off --size 72x56"
  add "$in --tf ct-bone --skip off --size 72x56"
  add "$in --tf ct-bone --step 2.5 --ert 0.9 --size 72x56"
  for mode in mip minip average xray iso; do
    add "$in --mode $mode --size 72x56"
    add "$in --mode $mode --skip off --size 72x56"
  done
  add "$in --mode iso --shade off --size 72x56"
  add "$in --mode mip --window 0,500 --size 72x56"
  add "$in --mode xray --mu 0.05 --mu-zero 100 --size 72x56"
done
sl="${inputs[0]}"
for sched in flowgraph queues levels; do
  for levels in 1 3 5; do
    add "$sl --tf ct-bone --scheduler $sched --levels $levels --size 100x75"
    add "$sl --mode mip --scheduler $sched --levels $levels --size 100x75"
  done
  add "$sl --tf ct-skin --scheduler $sched --tile 32 --size 100x75"
done
for b in 2 5 8 32; do
  add "$sl --tf ct-bone --layout blocked --block-size $b --size 80x64"
  add "$sl --mode iso --layout blocked --block-size $b --levels 4 --size 80x64"
done
add "$sl --tf ct-bone --threads 1 --size 64x64"
add "$sl --tf ct-bone --threads 3 --levels 4 --size 64x64"
add "$sl --tf ct-bone --ortho --azimuth 30 --elevation 20 --size 64x48"
add "$sl --tf ct-bone --azimuth 200 --elevation -40 --zoom 3 --size 64x48"
add "$sl --tf ct-bone --zoom 0.3 --size 64x48"
add "$sl --tf ct-bone --eye 0,-40,0 --look-at 0,0,0 --up 0,0,1 --size 64x48"
add "$sl --tf ct-bone --background 0.2,0.3,0.4 --fov 50 --size 64x48"
add "$sl --tf ct-bone --macrocell 4 --size 64x48"
add "$sl --tf ct-bone --macrocell 16 --preintegrate on --size 64x48"
add "$sl --tf ct-bone --reference --size 32x24"
add "$sl --mode mip --reference --size 32x24"
add "$sl --mode iso --reference --size 32x24"
add "$sl --mode xray --reference --size 32x24"
add "$sl --mode average --reference --size 32x24"

differ=0
i=0
for c in "${cases[@]}"; do
  i=$((i + 1))
  # shellcheck disable=SC2086
  "$old_tc" render $c -q -o "$work/old-$i.exr" >/dev/null
  # shellcheck disable=SC2086
  "$new_tc" render $c -q -o "$work/new-$i.exr" >/dev/null
  # Pixels, every channel, exactly (the files themselves differ in their DateTime).
  if ! idiff -q -fail 0 -failpercent 0 -warn 0 -warnpercent 0 "$work/old-$i.exr" "$work/new-$i.exr" >/dev/null; then
    echo "DIFFERENT: render $c"
    differ=$((differ + 1))
  fi
done
echo "compare: ${#cases[@]} images, $differ different ($base_rev = ${base_sha:0:10} vs $new_build)"
[ "$differ" -eq 0 ]
