#!/usr/bin/env bash
# The viewer's window end to end, under xvfb-run (Mesa's software OpenGL): a real server, a
# scripted viewer, and the files it writes checked against `tilecast render`.
#   - after `camera` and `wait-complete`, save-frame is render's image at that camera, bit for bit;
#   - the frame's region of the window's screenshot is that image (drawn 1:1, nearest);
#   - the statistics overlay's region differs from a screenshot taken with the overlay off;
#   - a panned, re-coloured view saved as a session renders offline to the frame the viewer had,
#     and so does the still view after a drag (whose frames used the step chosen before it);
#   - a second viewer joining as a follower shows the frame the first one asked for, and a third
#     that loads a session (with another quality target) shows what render --session renders;
#   - `tilecast demo --frames 2` opens the window when there is a display, and ends by itself.
# Exit code 4 (the suite's "skipped") when no X server can be started here.
# Usage: window_test.sh TILECAST_BINARY WORK_DIR
set -u
tc=$1 work=$2
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
py() { /usr/bin/python3 -c "$@"; }

command -v xvfb-run >/dev/null || { echo "skipped: xvfb-run is not installed (Debian: xvfb, xauth)"; exit 4; }
# xvfb-run -a looks for a free display from 99 up, so two test runs starting at once on one
# machine can pick the same one: start each search at a random number.
xvfb() { xvfb-run -a -n $((100 + RANDOM % 20000)) -s "-screen 0 1400x900x24" "$@"; }
xvfb true 2>xvfb.err || { echo "skipped: no X server could be started: $(cat xvfb.err)"; exit 4; }
# Under -DTILECAST_SANITIZE (ASAN_OPTIONS set): Mesa dlcloses its DRI driver at exit, so the blocks
# the driver's globals still point to become unreachable and LeakSanitizer reports them (2 × 56
# bytes a window) from an unloaded module, which no suppression can name. The window runs with the
# driver preloaded (after the ASan runtime, which must come first), so it stays mapped; a leak of
# our own still shows.
window_env=()
if [ -n "${ASAN_OPTIONS:-}" ] && asan=$(ldd "$tc" | awk '/libasan/ {print $3}') && [ -n "$asan" ]; then
  for dri in /usr/lib/x86_64-linux-gnu/dri/swrast_dri.so /usr/lib/dri/swrast_dri.so; do
    [ -e "$dri" ] && window_env=(env "LD_PRELOAD=$asan $dri") && break
  done
fi

"$tc" serve phantom:shepp-logan --bind tcp://127.0.0.1:0 --size 256x256 -q >serve.json 2>serve.err &
server=$!
trap 'kill $server 2>/dev/null; wait $server 2>/dev/null' EXIT
# The server prints its endpoints once it listens: wait for that line, at most 30 s.
for _ in $(seq 300); do [ -s serve.json ] && break; kill -0 $server 2>/dev/null || break; sleep 0.1; done
endpoint=$(py "import json; print(json.load(open('serve.json'))['control'])") || { echo "FAIL: no server: $(cat serve.err)"; exit 1; }

cat >drive.txt <<'SCRIPT'
camera 30 10 1.2
wait-complete
save-frame frame.png
screenshot with-overlay.png
stats stats.json
overlay off
screenshot without-overlay.png
pan 24 -10
tf ct-glass
wait-complete
save-frame panned.png
session-save session.json
drag 60 -20 500
wait-complete
stats drag.json
save-frame dragged.png
session-save dragged.json
quit
SCRIPT
xvfb "${window_env[@]}" timeout 120 "$tc" view "$endpoint" --script drive.txt --window 1400x900 >drive.out 2>&1 ||
  fail "the scripted viewer failed: $(cat drive.out)"

"$tc" render phantom:shepp-logan --size 256x256 --azimuth 30 --elevation 10 --zoom 1.2 -q -o render.png
identical() { "$tc" diff "$1" "$2" | grep -q '"identical": *true'; }
identical frame.png render.png || fail "save-frame differs from tilecast render: $("$tc" diff frame.png render.png)"

# Rectangles from the viewer's own statistics: [x, y, width, height] in window pixels.
rect() { py "import json; r = json.load(open('stats.json'))['$1']; print('%dx%d+%d+%d' % (r[2], r[3], r[0], r[1]))"; }
frame_rect=$(rect frame_rect) overlay_rect=$(rect overlay_rect)
[ "${frame_rect%%+*}" = 256x256 ] || fail "frame_rect is not the frame's size: $frame_rect"
oiiotool with-overlay.png --cut "$frame_rect" -o frame-region.png
identical frame-region.png frame.png || fail "the screenshot's frame region differs from save-frame: $("$tc" diff frame-region.png frame.png)"
[ "${overlay_rect%%x*}" -gt 0 ] || fail "no overlay rectangle in stats.json: $overlay_rect"
oiiotool with-overlay.png --cut "$overlay_rect" -o overlay-on.png
oiiotool without-overlay.png --cut "$overlay_rect" -o overlay-off.png
identical overlay-on.png overlay-off.png && fail "the overlay region is the same with the overlay off"
# wait-complete also waited for the server's own numbers of the frame on screen.
py "import json, sys; d = json.load(open('stats.json')); s = d['server']
sys.exit(0 if s and s['epoch'] == d['epoch'] and s['done'] and s['renderMs'] > 0 and s['stepMm'] > 0 else 1)" ||
  fail "stats.json lacks the server's frame_stats of the frame shown: $(py "import json; print(json.load(open('stats.json'))['server'])")"
oiiotool without-overlay.png --cut "$frame_rect" -o frame-region-off.png
identical frame-region-off.png frame.png || fail "without the overlay, the frame region changed"

"$tc" render phantom:shepp-logan --session session.json -q -o session.png
identical session.png panned.png || fail "render --session differs from the viewer's frame: $("$tc" diff session.png panned.png)"
identical session.png render.png && fail "the panned, re-coloured view is the same image as the first"
# A drag's frames use the step chosen for the still frame before it; the still frame after it is
# again the quality target's own choice, as render chooses it.
py "import json, sys; d = json.load(open('drag.json'))['drag']; sys.exit(0 if d['step_mm'] > 0 and d['previews'] > 0 else 1)" ||
  fail "the drag was not rendered at the still frame's step: $(py "import json; print(json.load(open('drag.json'))['drag'])")"
"$tc" render phantom:shepp-logan --session dragged.json -q -o dragged-render.png
identical dragged-render.png dragged.png || fail "the still frame after a drag differs from render: $("$tc" diff dragged-render.png dragged.png)"
identical dragged.png panned.png && fail "the drag did not turn the view"

printf 'wait-complete\nsave-frame followed.png\nquit\n' >follow.txt
xvfb "${window_env[@]}" timeout 120 "$tc" view "$endpoint" --follow --script follow.txt >follow.out 2>&1 ||
  fail "the following viewer failed: $(cat follow.out)"
identical followed.png dragged.png || fail "the follower does not show the driver's frame"

# A session loaded into a viewer sets the server's quality target too, as render --session does.
py "import json; s = json.load(open('dragged.json')); s['render']['quality'] = 30; json.dump(s, open('q30.json', 'w'))"
printf 'session-load q30.json\nwait-complete\nsave-frame q30.png\nquit\n' >load.txt
xvfb "${window_env[@]}" timeout 120 "$tc" view "$endpoint" --script load.txt >load.out 2>&1 || fail "the session-loading viewer failed: $(cat load.out)"
"$tc" render phantom:shepp-logan --session q30.json -q -o q30-render.png
identical q30.png q30-render.png || fail "a loaded session's frame differs from render --session: $("$tc" diff q30.png q30-render.png)"

# A server with a dose: a loaded session's dose look and crop box go to it, and its frame is the
# one render --session makes of the same scene.
"$tc" serve phantom:shepp-logan --dose phantom:head-dose --bind tcp://127.0.0.1:0 --size 128x128 -q >dose-serve.json 2>dose-serve.err &
dose_server=$!
trap 'kill $server $dose_server 2>/dev/null; wait $server $dose_server 2>/dev/null' EXIT
for _ in $(seq 300); do [ -s dose-serve.json ] && break; kill -0 $dose_server 2>/dev/null || break; sleep 0.1; done
dose_endpoint=$(py "import json; print(json.load(open('dose-serve.json'))['control'])") ||
  fail "no server with a dose: $(cat dose-serve.err)"
cat >dose-session.json <<'JSON'
{"version": 2, "camera": {"azimuth": 35, "elevation": 15, "zoom": 1.3}, "render": {"size": [128, 128]},
 "dose": {"style": "colormap", "colourMap": "hot", "opacityPerMm": 0.2, "prescriptionGy": 60,
          "structureStyle": "surfaces"},
 "crop": {"enabled": true, "lo": [0, 0.3, 0], "hi": [1, 1, 0.8]}}
JSON
printf 'session-load dose-session.json\nwait-complete\nsave-frame dose-view.png\nquit\n' >dose.txt
xvfb "${window_env[@]}" timeout 120 "$tc" view "$dose_endpoint" --script dose.txt >dose.out 2>&1 ||
  fail "the viewer of the dose failed: $(cat dose.out)"
"$tc" render phantom:shepp-logan --dose phantom:head-dose --session dose-session.json -q -o dose-render.png
identical dose-view.png dose-render.png || fail "the viewer's dose frame differs from render --session: $("$tc" diff dose-view.png dose-render.png)"
"$tc" render phantom:shepp-logan --dose phantom:head-dose --size 128x128 --azimuth 35 --elevation 15 -q -o dose-default.png
identical dose-view.png dose-default.png && fail "the session's dose look and crop changed nothing on the server"

# The README's main command with a display: the demo opens the window (not the headless viewer)
# and --frames ends it.
xvfb "${window_env[@]}" timeout 120 "$tc" demo --frames 2 --bind tcp://127.0.0.1:0 --size 64x64 --window 640x480 >demo.out 2>&1 ||
  fail "tilecast demo --frames 2 did not end by itself with a display: $(cat demo.out)"
grep -q "no window" demo.out && fail "tilecast demo ran headless although a display was there: $(cat demo.out)"
[ -e demo-frames ] && fail "tilecast demo saved PNGs although a display was there"

[ "$failures" -eq 0 ] && echo "window: ok"
exit $((failures > 0))
