#!/usr/bin/env bash
# Usage: cli_test.sh CASE TILECAST_BINARY WORK_DIR DATA_DIR
set -u
case_name=$1 tc=$2 work=$3 data=$4
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
failures=0

fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# expect CODE PATTERN -- command...: runs the command, checks its exit code and that stdout+stderr
# match PATTERN (an extended regex), and that nothing printed a stack trace or an abort.
expect() {
  local code=$1 pattern=$2
  shift 3
  local out rc
  out=$("$@" 2>&1)
  rc=$?
  [ "$rc" -eq "$code" ] || fail "'$*' exited $rc, expected $code. Output: $out"
  [ -z "$pattern" ] || grep -Eq -- "$pattern" <<<"$out" || fail "'$*' output does not match /$pattern/: $out"
  if grep -Eq 'terminate called|Aborted|Segmentation|what\(\):' <<<"$out"; then fail "'$*' crashed: $out"; fi
}

png_size() { python3 - "$1" <<'PY'
import struct, sys
with open(sys.argv[1], 'rb') as f:
    head = f.read(24)
assert head[:8] == b'\x89PNG\r\n\x1a\n', 'not a PNG'
print('%dx%d' % struct.unpack('>II', head[16:24]))
PY
}

case $case_name in
help)
  expect 0 "render" -- "$tc" --help
  for sub in render info phantom convert dvh; do expect 0 "Usage|OPTIONS" -- "$tc" $sub --help; done
  expect 2 "subcommand is required" -- "$tc"
  ;;
params)
  # The one parameter description: docs/PROTOCOL.md's table is `tilecast params --markdown`.
  expect 0 "--step" -- "$tc" params
  "$tc" params --json | python3 -c 'import json, sys; t = json.load(sys.stdin); assert {p["name"] for p in t} >= {"step", "quality", "tf", "azimuth"}' \
    || fail "params --json is not the table"
  doc="$(dirname "$0")/../../docs/PROTOCOL.md"
  "$tc" params --markdown > table.md || fail "params --markdown failed"
  sed -n '/^<!-- parameters: tilecast params --markdown -->$/,/^<!-- end of parameters -->$/p' "$doc" | sed '1d;$d' > doc-table.md
  [ -s doc-table.md ] || fail "docs/PROTOCOL.md has no parameter table between its markers"
  diff -u doc-table.md table.md > table.diff || fail "docs/PROTOCOL.md's parameter table is not tilecast params --markdown (run tools/update_protocol_table.sh): $(cat table.diff)"
  ;;
keygen-serve)
  # CURVE keys: NAME.key private (0600), NAME.pub public, never overwritten.
  expect 0 "" -- "$tc" keygen server
  [ "$(stat -c %a server.key)" = "600" ] || fail "server.key is not mode 0600"
  grep -q 'public-key = "' server.pub || fail "server.pub has no public key"
  grep -q 'secret-key' server.pub && fail "server.pub holds the secret key"
  expect 1 "server.*not overwriting" -- "$tc" keygen server
  # Without a key only loopback is served; a wildcard bind needs a host to advertise (finding 9).
  expect 2 "--insecure" -- "$tc" serve phantom:sphere:16 --bind tcp://0.0.0.0:0
  expect 2 "--advertise" -- "$tc" serve phantom:sphere:16 --bind tcp://0.0.0.0:0 --insecure
  expect 2 "--allow" -- "$tc" serve phantom:sphere:16 --key server.key
  expect 2 "--key" -- "$tc" serve phantom:sphere:16 --allow .
  expect 2 "^tilecast: --step: 1e-300 mm is below the smallest step" -- "$tc" serve phantom:sphere:16 --step 1e-300
  expect 2 "tcp://localhost:5555" -- "$tc" view --headless localhost:5555
  ;;
render-default)
  expect 0 '"render_ms"' -- "$tc" render phantom:shepp-logan --size 96x64 --stats -o default.png
  [ "$(png_size default.png)" = "96x64" ] || fail "default.png has the wrong size"
  out=$("$tc" render phantom:shepp-logan --size 32x32 --stats --threads 1 -q -o s.png)
  grep -Eq '"threads": ?1' <<<"$out" || fail "--threads 1 not reported: $out"
  grep -Eq '"width": ?32' <<<"$out" || fail "image size not reported: $out"
  ;;
render-modes)
  for m in composite mip minip average xray iso; do
    expect 0 "" -- "$tc" render phantom:sphere:32 --mode $m --size 24x24 -o $m.png
    [ -s $m.png ] || fail "$m.png not written"
  done
  expect 0 "" -- "$tc" render phantom:shepp-logan:32 --ortho --eye 0,-400,0 --look-at 0,0,0 --up 0,0,1 \
    --size 16x16 --step 0.5 --shade off --ert 0.95 --background 0.1,0.2,0.3 -o look.exr
  [ -s look.exr ] || fail "look.exr not written"
  cat > tf.json <<'JSON'
{"colour": [[0, 1, 0, 0], [1000, 1, 1, 1]], "opacity": [[0, 0], [1000, 0.5]]}
JSON
  expect 0 "" -- "$tc" render phantom:sphere:32 --tf tf.json --size 8x8 -o tf.png
  ;;
render-errors)
  expect 2 "size" -- "$tc" render phantom:sphere:16 --size 0x5 -o a.png
  expect 2 "size" -- "$tc" render phantom:sphere:16 --size banana -o a.png
  expect 2 "eye" -- "$tc" render phantom:sphere:16 --eye 1,2 --look-at 0,0,0 -o a.png
  expect 2 "parallel|coincide" -- "$tc" render phantom:sphere:16 --eye 0,0,5 --look-at 0,0,0 --up 0,0,1 -o a.png
  expect 2 "png" -- "$tc" render phantom:sphere:16 -o a.bmpx
  expect 2 "mode" -- "$tc" render phantom:sphere:16 --mode nonsense -o a.png
  expect 1 "unknown phantom" -- "$tc" render phantom:teapot -o a.png
  # Every bad parameter is a usage error (2) that names its option; a missing input file is 1.
  expect 2 "^tilecast: --tf: unknown preset 'nope'.*ct-bone" -- "$tc" render phantom:sphere:16 --tf nope -o a.png
  expect 2 "^tilecast: --tf: cannot open the transfer function file 'missing.json'" -- \
    "$tc" render phantom:sphere:16 --tf missing.json -o a.png
  echo '{"colour": 3}' > bad.json
  expect 2 "bad.json.*colour" -- "$tc" render phantom:sphere:16 --tf bad.json -o a.png
  echo '{"color": [[0, 1, 1, 1]], "opacity": [[0, 0.5]], "colour": [[0, 1, 0, 0]]}' > both.json
  expect 2 "both.json.*not both" -- "$tc" render phantom:sphere:16 --tf both.json -o a.png
  echo '{"colour": [[0, 1, 1, 1]], "opacity": [[0, 0.5]], "opacty": [[0, 1]]}' > typo.json
  expect 2 "typo.json.*opacty.*unknown field" -- "$tc" render phantom:sphere:16 --tf typo.json -o a.png
  # A tiny step is refused, not rendered black (finding 6); so is one beyond the sample budget.
  expect 2 "^tilecast: --step: 1e-300 mm is below the smallest step" -- "$tc" render phantom:sphere:16 --step 1e-300 -o a.png
  expect 2 "^tilecast: --step: 0.0003 mm would take .* the budget of 2\^18" -- "$tc" render phantom:sphere:64 --step 0.0003 -o a.png
  # Garbage values (finding 7), conflicts and meaningless options.
  expect 2 "^tilecast: --background: value 1 must be in 0..1" -- "$tc" render phantom:sphere:16 --background 1e308,-1e308,5 -o a.png
  expect 2 "^tilecast: --azimuth: must be in -3600..3600" -- "$tc" render phantom:sphere:16 --azimuth 1e308 -o a.png
  expect 2 "^tilecast: --mu: has no meaning in mode composite" -- "$tc" render phantom:sphere:16 --mu 0.1 -o a.png
  expect 2 "^tilecast: --fov: has no meaning for an orthographic orbit" -- "$tc" render phantom:sphere:16 --ortho --fov 20 -o a.png
  expect 2 "^tilecast: --azimuth: conflicts with eye" -- "$tc" render phantom:sphere:16 --azimuth 10 --eye 1,2,3 --look-at 0,0,0 -o a.png
  expect 2 "^tilecast: --tile: .*multiple" -- "$tc" render phantom:sphere:16 --levels 5 --tile 8 -o a.png
  expect 2 "^tilecast: --block-size: has no meaning with the linear layout" -- "$tc" render phantom:sphere:16 --block-size 4 -o a.png
  expect 2 "^tilecast: --size: value 1 must be in 1..8192" -- "$tc" render phantom:sphere:16 --size 16384x16 -o a.png
  expect 2 "^tilecast: --preintegrate: has no meaning for --reference" -- "$tc" render phantom:sphere:16 --reference --preintegrate on -o a.exr
  # Window/level has a meaning in composite: it moves the transfer function, so the image changes.
  "$tc" render phantom:shepp-logan:32 --size 24x24 -q -o plain.png || fail "plain render failed"
  "$tc" render phantom:shepp-logan:32 --size 24x24 -q --window -1000,1000 -o windowed.png || fail "windowed render failed"
  cmp -s plain.png windowed.png && fail "--window changed nothing in composite"
  expect 2 "step" -- "$tc" render phantom:sphere:16 --step -1 -o a.png
  expect 1 "a_dir/x.png" -- "$tc" render phantom:sphere:16 -o a_dir/x.png
  ;;
render-dose)
  # A dose drawn over the image: it changes the image, and the bands and the colour map differ.
  "$tc" render phantom:shepp-logan:32 --size 24x24 -q -o ct.png || fail "plain render failed"
  expect 0 "" -- "$tc" render phantom:shepp-logan:32 --dose phantom:shepp-logan:32 --prescription 30 --dose-opacity 1 --size 24x24 -q -o bands.png
  expect 0 "" -- "$tc" render phantom:shepp-logan:32 --dose phantom:shepp-logan:32 --prescription 30 --dose-opacity 1 \
    --dose-style colormap --dose-floor 20 --size 24x24 -q -o wash.png
  cmp -s ct.png bands.png && fail "--dose changed nothing"
  cmp -s bands.png wash.png && fail "--dose-style colormap changed nothing"
  # What does not fit is refused by name: a usage error (2), an unreadable dose file 1.
  expect 2 "^tilecast: --dose-style: has no meaning: the scene has no dose field" -- \
    "$tc" render phantom:shepp-logan:32 --dose-style colormap -o a.png
  expect 2 "^tilecast: --dose-floor: has no meaning for the isodose style" -- \
    "$tc" render phantom:shepp-logan:32 --dose phantom:shepp-logan:32 --dose-floor 5 -o a.png
  # --dose-tf: a preset colour map, or a function over % of the prescription from a file.
  expect 0 "" -- "$tc" render phantom:shepp-logan:32 --dose phantom:shepp-logan:32 --prescription 30 --dose-opacity 1 \
    --dose-style colormap --dose-floor 20 --dose-tf hot --size 24x24 -q -o hot.png
  cmp -s wash.png hot.png && fail "--dose-tf hot changed nothing"
  printf '{"colour": [[20, 0, 1, 0], [120, 1, 0, 1]], "opacity": [[20, 0], [100, 0.6]]}' > dose-tf.json
  expect 0 "" -- "$tc" render phantom:shepp-logan:32 --dose phantom:shepp-logan:32 --prescription 30 \
    --dose-style colormap --dose-tf dose-tf.json --size 24x24 -q -o own.png
  cmp -s wash.png own.png && fail "--dose-tf FILE changed nothing"
  expect 2 "^tilecast: --dose-tf: has no meaning for the isodose style" -- \
    "$tc" render phantom:shepp-logan:32 --dose phantom:shepp-logan:32 --dose-tf hot -o a.png
  expect 2 "^tilecast: --dose-tf: unknown preset 'cold' .known: wash, hot, red." -- \
    "$tc" render phantom:shepp-logan:32 --dose phantom:shepp-logan:32 --dose-style colormap --dose-tf cold -o a.png
  expect 2 "^tilecast: --dose-opacity: has no meaning with a dose transfer function" -- \
    "$tc" render phantom:shepp-logan:32 --dose phantom:shepp-logan:32 --dose-style colormap --dose-tf dose-tf.json \
    --dose-opacity 2 -o a.png
  printf '{"colour": [[20, 0, 1, 0]], "opacity": [[20, 0], [10, 0.6]]}' > unsorted.json
  expect 2 "^tilecast: --dose-tf: unsorted.json" -- \
    "$tc" render phantom:shepp-logan:32 --dose phantom:shepp-logan:32 --dose-style colormap --dose-tf unsorted.json -o a.png
  expect 2 "^tilecast: --mode: mip projects one field.*'dose'" -- \
    "$tc" render phantom:shepp-logan:32 --dose phantom:shepp-logan:32 --mode mip -o a.png
  expect 2 "^tilecast: --preintegrate: .*'dose'" -- \
    "$tc" render phantom:shepp-logan:32 --dose phantom:shepp-logan:32 --preintegrate on -o a.png
  expect 2 "^tilecast: --dose: the dose has no patient space" -- "$tc" render phantom:shepp-logan:32 --dose phantom:sphere:16 -o a.png
  expect 2 "^tilecast: --allow-frame-mismatch: needs --dose" -- "$tc" render phantom:shepp-logan:32 --allow-frame-mismatch -o a.png
  expect 2 "^tilecast: --prescription: has no meaning: the scene has no dose field" -- \
    "$tc" serve phantom:shepp-logan:32 --prescription 60 --bind tcp://127.0.0.1:0 --pub tcp://127.0.0.1:0
  expect 1 "^tilecast: --dose: nothere.nrrd" -- "$tc" render phantom:shepp-logan:32 --dose nothere.nrrd -o a.png
  # A dose far from the image: the grids do not overlap.
  "$tc" phantom shepp-logan --size 16 -o far.nrrd || fail "phantom failed"
  sed -i 's/^space origin: .*/space origin: (5000,5000,5000)/' far.nrrd
  grep -q "^space origin: (5000" far.nrrd || fail "far.nrrd has no space origin line to move"
  expect 2 "^tilecast: --dose: .*overlap" -- "$tc" render phantom:shepp-logan:32 --dose far.nrrd -o a.png
  ;;
render-surfaces)
  # Isodose surfaces and structures: each changes the image; what does not fit is refused by name.
  "$tc" phantom shepp-logan --size 32 -o ct.nrrd || fail "phantom failed"
  "$tc" render ct.nrrd --dose phantom:head-dose --size 24x24 -q -o bands.png || fail "bands failed"
  expect 0 "" -- "$tc" render ct.nrrd --dose phantom:head-dose --dose-style surfaces --size 24x24 -q -o shells.png
  expect 0 "" -- "$tc" render ct.nrrd --dose phantom:head-dose --dose-style surfaces --isodose 95 --size 24x24 -q -o one.png
  cmp -s bands.png shells.png && fail "--dose-style surfaces changed nothing"
  cmp -s shells.png one.png && fail "--isodose changed nothing"
  # A label volume: a 48 mm cube of label 1 inside the head, in patient space.
  printf 'NRRD0004\ntype: uint8\ndimension: 3\nspace: left-posterior-superior\nsizes: 6 6 6\n' > labels.nrrd
  printf 'space directions: (8,0,0) (0,8,0) (0,0,8)\nspace origin: (-20,-20,-20)\nencoding: raw\n\n' >> labels.nrrd
  head -c 216 /dev/zero | tr '\0' '\1' >> labels.nrrd
  expect 0 "" -- "$tc" render ct.nrrd --tf ct-glass --structures labels.nrrd --labels --names cube --size 24x24 -q -o st.png
  "$tc" render ct.nrrd --tf ct-glass --size 24x24 -q -o plain.png || fail "plain render failed"
  cmp -s plain.png st.png && fail "--structures changed nothing"
  expect 0 "" -- "$tc" render ct.nrrd --tf ct-glass --structures labels.nrrd --labels --names cube \
    --structure-style outlines --size 24x24 -q -o outline.png
  cmp -s st.png outline.png && fail "--structure-style outlines changed nothing"
  expect 2 "^tilecast: --surface-opacity: has no meaning: the scene has no structure drawn as a surface" -- \
    "$tc" render ct.nrrd --structures labels.nrrd --labels --structure-style outlines --surface-opacity 0.5 -o a.png
  expect 2 "^tilecast: --structure-style: has no meaning: the scene has no structure" -- \
    "$tc" render ct.nrrd --structure-style outlines -o a.png
  expect 2 "^tilecast: --names: needs --structures" -- "$tc" render ct.nrrd --names a,b -o a.png
  expect 2 "^tilecast: --surface-opacity: has no meaning" -- "$tc" render ct.nrrd --surface-opacity 0.5 -o a.png
  expect 2 "^tilecast: --isodose: has no meaning: the scene has no dose field" -- "$tc" render ct.nrrd --isodose 50 -o a.png
  expect 1 "^tilecast: --structures: " -- "$tc" render ct.nrrd --structures nothere.nrrd -o a.png
  ;;
render-clip)
  # A repeated --clip is several planes; one plane through the middle halves what is drawn, two
  # cut more, and a crop box around the whole head changes nothing.
  "$tc" render phantom:shepp-logan:32 --size 24x24 -q -o whole.png || fail "plain render failed"
  expect 0 "" -- "$tc" render phantom:shepp-logan:32 --size 24x24 --clip 1,0,0,0 -q -o one.png
  expect 0 "" -- "$tc" render phantom:shepp-logan:32 --size 24x24 --clip 1,0,0,0 --clip 0,0,1,5 -q -o two.png
  expect 0 "" -- "$tc" render phantom:shepp-logan:32 --size 24x24 --crop -500,500,-500,500,-500,500 -q -o around.png
  cmp -s whole.png one.png && fail "--clip changed nothing"
  cmp -s one.png two.png && fail "a second --clip changed nothing"
  cmp -s whole.png around.png || fail "a crop box around the whole head changed the image"
  expect 2 "^tilecast: --clip: plane 1 has a zero normal" -- "$tc" render phantom:shepp-logan:32 --clip 0,0,0,1 -o a.png
  expect 2 "^tilecast: --clip: list 2: expected 4 numbers" -- \
    "$tc" render phantom:shepp-logan:32 --clip 0,0,1,1 --clip 0,1 -o a.png
  expect 2 "^tilecast: --crop: Y0 must be below Y1" -- "$tc" render phantom:shepp-logan:32 --crop 0,1,5,2,0,1 -o a.png
  expect 2 "^tilecast: --clip: at most 6 lists" -- "$tc" serve phantom:shepp-logan:32 --bind tcp://127.0.0.1:0 \
    --pub tcp://127.0.0.1:0 --clip 0,0,1,1 --clip 0,0,1,1 --clip 0,0,1,1 --clip 0,0,1,1 --clip 0,0,1,1 \
    --clip 0,0,1,1 --clip 0,0,1,1
  ;;
phantom-info-convert)
  expect 0 "" -- "$tc" phantom shepp-logan --size 24 -o sl.nrrd
  expect 0 "dims: +24 x 24 x 24" -- "$tc" info sl.nrrd
  expect 0 "type: +i16" -- "$tc" info sl.nrrd
  expect 0 "range: +-1000 .. [0-9]+" -- "$tc" info sl.nrrd
  expect 0 "" -- "$tc" convert sl.nrrd sl_u8.nhdr --type u8 --rescale --gzip
  expect 0 "type: +u8" -- "$tc" info sl_u8.nhdr
  expect 0 "range: +0 .. 255" -- "$tc" info sl_u8.nhdr
  expect 0 "" -- "$tc" convert sl.nrrd copy.nrrd
  cmp -s <("$tc" info sl.nrrd | tail -n +2) <("$tc" info copy.nrrd | tail -n +2) || fail "convert changed the volume"
  expect 2 "nrrd" -- "$tc" phantom sphere -o s.vtk
  expect 2 "1..1024" -- "$tc" phantom sphere --size 0 -o s.nrrd
  ;;
render-progressive)
  "$tc" render phantom:shepp-logan:48 --size 50x37 -q -o one.png || fail "one-shot render failed"
  expect 0 '"levels": ?4' -- "$tc" render phantom:shepp-logan:48 --size 50x37 --levels 4 --stats -o l4.png
  expect 0 '"scheduler": ?"queues"' -- "$tc" render phantom:shepp-logan:48 --size 50x37 --tile 8 --scheduler queues \
    --layout blocked --block-size 5 --trace trace.json --stats -o q8.png
  expect 0 '"tile": ?16' -- "$tc" render phantom:shepp-logan:48 --size 50x37 --levels 3 --tile 16 --scheduler levels \
    --stats -o l3.png
  for f in l4.png q8.png l3.png; do cmp -s one.png $f || fail "$f differs from the one-shot image"; done
  grep -q '"traceEvents"' trace.json || fail "trace.json is not a Chrome trace"
  expect 0 "flowgraph" -- "$tc" simulate trace.json --procs 1,2,4
  # Zoomed out, most tiles are empty: delivered as fills, the image unchanged, the trace replayable.
  expect 0 '"empty_tiles": ?[1-9]' -- "$tc" render phantom:shepp-logan:48 --size 50x37 --zoom 0.4 --levels 4 \
    --trace fills.json --stats -o z4.png
  "$tc" render phantom:shepp-logan:48 --size 50x37 --zoom 0.4 -q -o z1.png || fail "zoomed-out render failed"
  cmp -s z1.png z4.png || fail "z4.png (with fills) differs from the one-shot image"
  expect 0 "flowgraph" -- "$tc" simulate fills.json --procs 1,2
  expect 2 "tile" -- "$tc" render phantom:sphere:16 --tile 12 -o a.png
  expect 2 "levels" -- "$tc" render phantom:sphere:16 --levels 9 -o a.png
  expect 2 "block" -- "$tc" render phantom:sphere:16 --layout blocked --block-size 1 -o a.png
  expect 2 "scheduler" -- "$tc" render phantom:sphere:16 --scheduler fifo -o a.png
  ;;
diff-reference)
  "$tc" render phantom:shepp-logan:32 --size 24x20 -q -o fast.exr || fail "fast render failed"
  expect 0 '"reference": ?true' -- "$tc" render phantom:shepp-logan:32 --size 24x20 --reference --stats -o ref.exr
  expect 0 '"identical": ?true' -- "$tc" diff fast.exr fast.exr
  expect 0 '"psnr_db": ?[0-9]' -- "$tc" diff fast.exr ref.exr --heatmap heat.png
  [ -s heat.png ] || fail "no heat map written"
  "$tc" render phantom:shepp-logan:32 --size 20x24 -q -o other.exr
  expect 2 "sizes differ" -- "$tc" diff fast.exr other.exr
  expect 1 "missing.exr" -- "$tc" diff fast.exr missing.exr
  # Pre-integration renders and differs from point sampling at a coarse step; bad values are usage errors.
  "$tc" render phantom:shepp-logan:32 --size 24x20 -q --step 8 -o coarse.exr || fail "coarse render failed"
  "$tc" render phantom:shepp-logan:32 --size 24x20 -q --step 8 --preintegrate on -o coarse_pi.exr || fail "pre-integrated render failed"
  expect 0 '"identical": ?false' -- "$tc" diff coarse.exr coarse_pi.exr
  expect 2 "preintegrate" -- "$tc" render phantom:shepp-logan:32 --preintegrate maybe -o x.png
  ;;
render-repeat)
  # A warm-up frame, then N timed ones: render_ms is their median, the image the same as one frame.
  "$tc" render phantom:shepp-logan:32 --size 24x20 -q -o one.png || fail "one-frame render failed"
  out=$("$tc" render phantom:shepp-logan:32 --size 24x20 --repeat 3 --stats -q -o r3.png)
  grep -Eq '"render_ms_runs": ?\[[0-9.]+, ?[0-9.]+, ?[0-9.]+\]' <<<"$out" || fail "--repeat 3 did not report 3 runs: $out"
  python3 - "$out" <<'PY' || fail "render_ms is not the median of render_ms_runs: $out"
import json, statistics, sys
stats = json.loads(sys.argv[1])
assert abs(stats['render_ms'] - statistics.median(stats['render_ms_runs'])) < 1e-3
PY
  cmp -s one.png r3.png || fail "r3.png differs from the one-frame image"
  expect 0 '"render_ms_runs": ?\[[0-9.]+\]' -- "$tc" render phantom:shepp-logan:32 --size 24x20 --stats -o one.png
  expect 2 "repeat" -- "$tc" render phantom:shepp-logan:32 --size 24x20 --repeat -1 -o a.png
  expect 2 "repeat" -- "$tc" render phantom:shepp-logan:32 --size 24x20 --reference --repeat 2 -o a.exr
  ;;
load-errors)
  expect 1 "missing.nrrd" -- "$tc" info missing.nrrd
  printf 'NRRD0004\ntype: short\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\n' > trunc.nrrd
  expect 1 "trunc.nrrd" -- "$tc" info trunc.nrrd
  printf 'NRRD0004\ntype: short\ndimension: 3\nsizes: 4 4 4\nspacings: 1 0 1\nendian: little\nencoding: raw\n\n' > sp.nrrd
  head -c 128 /dev/zero >> sp.nrrd
  expect 1 "sp.nrrd.*spacings" -- "$tc" info sp.nrrd
  printf 'NRRD0004\ntype: quaternion\ndimension: 3\nsizes: 4 4 4\nencoding: raw\n\n' > ty.nrrd
  expect 1 "ty.nrrd.*type" -- "$tc" info ty.nrrd
  printf 'NRRD0004\ntype: short\ndimension: 3\nsizes: 4000000000 4000000000 4000000000\nendian: little\nencoding: raw\n\n' > big.nrrd
  expect 1 "big.nrrd.*sizes" -- "$tc" info big.nrrd
  echo data > vol.xyz
  expect 1 "vol.xyz.*(format|extension)" -- "$tc" info vol.xyz
  ;;
raw-input)
  head -c 2000 /dev/urandom > r.raw
  expect 0 "dims: +10 x 10 x 10" -- "$tc" info r.raw --raw-dims 10x10x10 --raw-type u16 --raw-endian big
  expect 1 "r.raw" -- "$tc" info r.raw --raw-dims 10x10x11 --raw-type u16
  expect 2 "raw-type" -- "$tc" info r.raw --raw-dims 10x10x10
  expect 2 "raw-type" -- "$tc" info r.raw --raw-dims 10x10x10 --raw-type double
  # Only the description's names: no aliases it does not list.
  expect 2 "^tilecast: --raw-type: .*u8" -- "$tc" info r.raw --raw-dims 10x10x10 --raw-type int16
  expect 2 "^tilecast: --type: expected one of u8, i16, u16, f32" -- "$tc" convert r.raw c.nrrd --raw-dims 10x10x10 --raw-type u16 --type uint8
  # The raw layout is typed and ranged by the one parameter description, like a frame's options.
  expect 2 "^tilecast: --raw-dims: value 1 must be in 1..1e\+09 voxels, got 0" -- "$tc" info r.raw --raw-dims 0x10x10 --raw-type u16
  expect 2 "^tilecast: --raw-dims: value 3 must be a whole number" -- "$tc" info r.raw --raw-dims 10x10x2.5 --raw-type u16
  expect 2 "^tilecast: --raw-spacing: value 2 must be in" -- "$tc" info r.raw --raw-dims 10x10x10 --raw-type u16 --raw-spacing 1,0,1
  if [ -f "$data/ct-head/CThead_256x256x113_int16_BE.raw" ]; then
    expect 0 "range: +0 .. 3272" -- "$tc" info "$data/ct-head/CThead_256x256x113_int16_BE.raw" \
      --raw-dims 256x256x113 --raw-type i16 --raw-endian big --raw-spacing 1,1,2
  else
    echo "skipped the CT head raw check: $data not found"
  fi
  ;;
info-json)
  # Every input kind through the same JSON: keys, types and the direction written as columns.
  jq_check() { /usr/bin/python3 -c "import json,sys; d=json.load(open(sys.argv[1])); $2" "$1" || fail "$3: $(head -c 400 "$1")"; }
  "$tc" info --json phantom:sphere:16 > ph.json || fail "info --json phantom failed"
  jq_check ph.json "assert d['dims']==[16,16,16] and d['type'] and len(d['direction'])==3 and len(d['range'])==2" "phantom JSON"
  "$tc" phantom shepp-logan --size 12 -o sl.nrrd && "$tc" info --json sl.nrrd > nrrd.json || fail "info --json nrrd failed"
  jq_check nrrd.json "assert d['dims']==[12,12,12] and d['type']=='i16' and 'modality' not in d" "NRRD JSON"
  head -c 2000 /dev/urandom > r.raw
  "$tc" info --json r.raw --raw-dims 10x10x10 --raw-type u16 > raw.json || fail "info --json raw failed"
  jq_check raw.json "assert d['dims']==[10,10,10] and d['type']=='u16'" "raw JSON"
  printf 'ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementSpacing = 1 2 3\nTransformMatrix = 0 1 0 -1 0 0 0 0 1\nOffset = 5 6 7\nElementDataFile = LOCAL\n' > m.mha
  head -c 8 /dev/zero >> m.mha
  "$tc" info --json m.mha > mha.json || fail "info --json mha failed"
  jq_check mha.json "assert d['spacing']==[1,2,3] and d['direction'][0]==[0,1,0] and d['direction'][1]==[-1,0,0] and d['origin']==[5,6,7]" "MetaImage direction columns"
  mkdir -p pgm && for k in 1 2 3; do printf 'P5\n4 3\n255\n' > pgm/s$k.pgm; head -c 12 /dev/zero >> pgm/s$k.pgm; done
  "$tc" info --json pgm > pgm.json || fail "info --json on a slice folder failed"
  jq_check pgm.json "assert d['dims']==[4,3,3]" "slice folder JSON"
  /usr/bin/python3 - <<'PY'
import struct
h = bytearray(348)
struct.pack_into('<i', h, 0, 348)
struct.pack_into('<8h', h, 40, 3, 3, 2, 2, 1, 1, 1, 1)
struct.pack_into('<2h', h, 70, 4, 16)                      # int16
struct.pack_into('<8f', h, 76, 1, 2, 2, 2, 0, 0, 0, 0)
struct.pack_into('<3f', h, 108, 352, 1, -1000)             # vox_offset, scl_slope, scl_inter
h[123] = 2                                                 # mm
struct.pack_into('<2h', h, 252, 0, 1)                      # qform 0, sform 1
struct.pack_into('<12f', h, 280, -2, 0, 0, 10, 0, 2, 0, 20, 0, 0, 2, 30)
h[344:348] = b'n+1\0'
open('v.nii', 'wb').write(bytes(h) + bytes(4) + struct.pack('<12h', *range(12)))
PY
  "$tc" info --json v.nii > nii.json || fail "info --json nii failed"
  jq_check nii.json "assert d['dims']==[3,2,2] and d['type']=='i16' and d['range']==[-1000,-989] and d['direction'][0]==[1,0,0] and d['origin']==[-10,-20,30]" "NIfTI JSON (sform, RAS to LPS)"
  if [ -d "$data/dicom-rt" ] && [ -d "$data/mr-dicom-series" ]; then
    "$tc" info --json "$data/dicom-rt/rtdose.dcm" > dose.json || fail "info --json RTDOSE failed"
    jq_check dose.json "assert d['dims']==[10,10,15] and d['spacing']==[10,10,5] and d['modality']=='RTDOSE' and d['units']=='RELATIVE' and d['series_uid']" "RTDOSE JSON"
    "$tc" info --json "$data/mr-dicom-series/dicom" > mr.json || fail "info --json MR series failed"
    jq_check mr.json "assert d['dims']==[512,512,120] and d['modality']=='MR' and d['type']=='u16' and abs(d['spacing'][2]-1.5)<1e-9" "MR series JSON"
    expect 0 "holds 2 series" -- "$tc" info "$data/dicom-rt"
    "$tc" info --json "$data/dicom-rt" > list.json || fail "info --json on two series failed"
    jq_check list.json "assert len(d['series'])==2 and {s['modality'] for s in d['series']}=={'CT','RTDOSE'}" "series list JSON"
    expect 0 "modality: +CT" -- "$tc" info "$data/dicom-rt" --series 1.3.6.1.4.1.5962.1.3.1.1.20040119072730.12322
    expect 1 "rtstruct.dcm.*no image" -- "$tc" info "$data/dicom-rt/rtstruct.dcm"
    if "$tc" info --json "$data/dicom-rt/rtdose.dcm" | grep -qiE 'lastname|firstname|phantom30sep'; then fail "patient name in info output"; fi
  else
    echo "skipped the DICOM checks: $data not found"
  fi
  expect 0 "columns" -- "$tc" info --help
  ;;
dvh)
  hn="$data/hn-ct-dose"
  expect 2 "dose" -- "$tc" dvh --structures x.nrrd
  expect 2 "--v" -- "$tc" dvh --dose phantom:ramp --structures phantom:box --v 20,abc
  expect 2 "exclude" -- "$tc" dvh --dose phantom:ramp --structures phantom:box --json --csv
  if [ -d "$hn" ]; then
    names=Brainstem,SpinalCord,RightParotid,LeftParotid,Esophagus,Larynx,Mandible,PTV56,PTV63,PTV70
    "$tc" dvh --dose "$hn/dose_Gy_128x128x128_float32.raw.nhdr" --structures "$hn/structures_bitmask_128x128x128_uint16.raw.nhdr" \
      --names $names --v 20,50 --json --plot dvh.png > dvh.json || fail "dvh --json failed"
    /usr/bin/python3 - dvh.json <<'PY' || fail "dvh JSON: $(head -c 600 dvh.json)"
import json, sys
s = json.load(open(sys.argv[1]))['structures']
assert [x['name'] for x in s][-1] == 'PTV70' and len(s) == 10
keys = {'name', 'voxels', 'volume_cc', 'min_gy', 'mean_gy', 'max_gy', 'D99_gy', 'D98_gy', 'D95_gy', 'D50_gy',
        'D2_gy', 'D1_gy', 'D0.1cc_gy', 'V20Gy_pct', 'V20Gy_cc', 'V50Gy_pct', 'V50Gy_cc'}
assert keys <= set(s[0]), set(s[0]) ^ keys
assert [x['voxels'] for x in s] == [795, 596, 1094, 976, 299, 207, 2201, 25423, 11220, 4150]
assert 66 < s[9]['D95_gy'] < 72 and s[9]['D99_gy'] <= s[9]['D95_gy'] <= s[9]['D50_gy'] <= s[9]['D2_gy']
PY
    [ "$(png_size dvh.png)" = "900x560" ] || fail "dvh.png missing or of the wrong size"
    expect 0 "^name,voxels,volume_cc" -- "$tc" dvh --dose "$hn/dose_Gy_128x128x128_float32.raw.nhdr" \
      --structures "$hn/structures_bitmask_128x128x128_uint16.raw.nhdr" --names Brainstem --csv
  else
    echo "skipped the OpenKBP DVH: $hn not found"
  fi
  if [ -d "$data/dicom-rt" ]; then
    expect 1 "different frames of reference" -- "$tc" dvh --dose "$data/dicom-rt/rtdose.dcm" --structures "$data/dicom-rt/rtstruct.dcm"
    expect 0 "combined anyway" -- "$tc" dvh --dose "$data/dicom-rt/rtdose.dcm" --structures "$data/dicom-rt/rtstruct.dcm" \
      --allow-frame-mismatch --names patient --json
    expect 1 "no ROI 'liver'" -- "$tc" dvh --dose "$data/dicom-rt/rtdose.dcm" --structures "$data/dicom-rt/rtstruct.dcm" \
      --allow-frame-mismatch --names liver
  fi
  ;;
render-annotate-session)
  identical() { "$tc" diff "$1" "$2" | grep -q '"identical": *true'; }
  expect 0 "" -- "$tc" render phantom:shepp-logan:48 --size 160x120 --azimuth 40 -q -o plain.png
  expect 0 "" -- "$tc" render phantom:shepp-logan:48 --size 160x120 --azimuth 40 --annotate -q -o annotated.png
  [ "$(png_size annotated.png)" = "160x120" ] || fail "annotated.png has the wrong size"
  identical plain.png annotated.png && fail "--annotate drew nothing"
  # A session holds what the viewer knew: its camera (the pan too), transfer function and settings.
  cat > session.json <<'JSON'
{"version": 1, "camera": {"azimuth": 40, "elevation": 0, "zoom": 1.3}, "render": {"size": [160, 120]}}
JSON
  expect 0 "" -- "$tc" render phantom:shepp-logan:48 --session session.json -q -o session.png
  identical session.png plain.png || fail "render --session differs from the same camera given as flags"
  cat > panned.json <<'JSON'
{"version": 1, "camera": {"azimuth": 40, "zoom": 1.3, "panMm": [20, 0]}, "render": {"size": [160, 120], "mode": "mip"}}
JSON
  expect 0 "" -- "$tc" render phantom:shepp-logan:48 --session panned.json --size 80x60 -q -o panned.png
  [ "$(png_size panned.png)" = "80x60" ] || fail "--size did not win over the session's size"
  # The dose's look of a session, as the viewer sends it: the same frame as the options that say
  # so; its crop box cuts (the planes themselves are tested with the viewer's model).
  cat > dose.json <<'JSON'
{"version": 2, "camera": {"azimuth": 40, "zoom": 1.3}, "render": {"size": [64, 48]},
 "dose": {"style": "colormap", "colourMap": "hot", "opacityPerMm": 0.2, "prescriptionGy": 60}}
JSON
  sed 's/"prescriptionGy": 60}/"prescriptionGy": 60}, "crop": {"enabled": true, "lo": [0, 0, 0.5], "hi": [1, 1, 1]}/' \
    dose.json > cropped.json
  expect 0 "" -- "$tc" render phantom:shepp-logan:48 --dose phantom:head-dose --session dose.json -q -o dose-session.png
  expect 0 "" -- "$tc" render phantom:shepp-logan:48 --dose phantom:head-dose --size 64x48 --azimuth 40 \
    --dose-style colormap --dose-tf hot --dose-opacity 0.2 --prescription 60 -q -o dose-flags.png
  expect 0 "" -- "$tc" render phantom:shepp-logan:48 --dose phantom:head-dose --session cropped.json -q -o cropped.png
  identical dose-session.png dose-flags.png || fail "render --session's dose differs from the same options"
  identical dose-session.png cropped.png && fail "the session's crop box cut nothing"
  echo '{"version": 1, "camera": {"zoom": -2}}' > bad.json
  expect 2 "session.*zoom" -- "$tc" render phantom:sphere:16 --session bad.json -o a.png
  expect 2 "session.*nope.json" -- "$tc" render phantom:sphere:16 --session nope.json -o a.png
  ;;
demo-headless)
  out=$("$tc" demo --headless --frames 2 --bind tcp://127.0.0.1:0 --size 64x48 --out frames 2>&1)
  [ $? -eq 0 ] || fail "demo --headless --frames 2 failed: $out"
  grep -q '"frame": *2' <<<"$out" || fail "demo did not report its second frame: $out"
  [ "$(png_size frames/frame-az000.png)" = "64x48" ] || fail "frames/frame-az000.png missing or the wrong size"
  [ -s frames/frame-az030.png ] || fail "frames/frame-az030.png missing: the camera did not turn"
  expect 2 "frames" -- "$tc" demo --frames -1 --bind tcp://127.0.0.1:0
  expect 1 "no display.*--headless" -- env -u DISPLAY -u WAYLAND_DISPLAY "$tc" view tcp://127.0.0.1:1
  ;;
*) fail "unknown case $case_name" ;;
esac

if [ $failures -gt 0 ]; then
  echo "$case_name: $failures failure(s)"
  exit 1
fi
echo "$case_name: ok"
