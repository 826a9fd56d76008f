#!/usr/bin/env bash
# The viewer's interactive rate: a server on the CT head at 512x512 and the window under
# xvfb-run (Mesa's software OpenGL), driven by a script: a still view completes, then a drag of
# DRAG_MS at 60 mouse events per second, then the still view completes again. Prints, per run,
# one JSON line: the drag's fresh previews per second (epochs whose complete level 0 was on screen
# with a camera at most 100 ms old), the camera-age medians by phase, the UI frame's phases, and
# the still view's completion time. Results and the machine are in docs/BENCHMARKS.md §8.
# Usage: bench/viewer_drag.sh TILECAST_BINARY [RUNS] [DRAG_MS] [extra script lines, e.g. "panel off"]
set -eu
tc=$(realpath "$1") runs=${2:-5} drag_ms=${3:-3000} extra=${4:-}
head=${TILECAST_DATA:-$(dirname "$0")/../../shared/data}/ct-head/CThead_256x256x113_int16_BE.raw.nhdr
[ -f "$head" ] || { echo "the CT head is not at $head (set TILECAST_DATA)"; exit 1; }
head=$(realpath "$head")
work=$(mktemp -d) && cd "$work"
"$tc" serve "$head" --bind tcp://127.0.0.1:0 --size 512x512 -q >serve.json &
server=$!
trap 'kill $server; wait $server 2>/dev/null; rm -rf "$work"' EXIT
for _ in $(seq 300); do [ -s serve.json ] && break; sleep 0.1; done
endpoint=$(/usr/bin/python3 -c "import json; print(json.load(open('serve.json'))['control'])")
cat >drag.txt <<SCRIPT
$extra
camera 0 0 1.3
wait-complete
drag 400 100 $drag_ms
stats drag.json
wait-complete
stats still.json
quit
SCRIPT
for run in $(seq "$runs"); do
  load=$(cut -d' ' -f1 /proc/loadavg)
  xvfb-run -a -n $((100 + RANDOM % 20000)) -s "-screen 0 1400x900x24" timeout 300 "$tc" view "$endpoint" --script drag.txt --window 1400x900 >view.log 2>&1
  /usr/bin/python3 - "$run" "$load" <<'PY'
import json, sys
d, s = json.load(open("drag.json")), json.load(open("still.json"))
g = d["drag"]
print(json.dumps({"run": int(sys.argv[1]), "load_before": float(sys.argv[2]),
                  "preview_fps": round(d["preview_fps"], 1), "previews": g["previews"], "fresh": g["fresh_previews"],
                  "drag_ms": round(g["duration_ms"]), "step_mm": round(g["step_mm"], 3), "age_median_ms": round(g["median_camera_age_ms"], 1),
                  "age_max_ms": round(g["max_camera_age_ms"], 1), "ok_ms": round(g["median_reply_ms"], 1),
                  "first_message_ms": round(g["median_first_message_ms"], 1), "level0_in_ms": round(g["median_level0_in_ms"], 1),
                  "ui_frames": g["ui_frames"], "ui_frame_ms": round(g["ui_frame_ms_mean"], 1),
                  "ui_build_ms": round(g["ui_build_ms_mean"], 2), "upload_ms": round(g["upload_ms_mean"], 2),
                  "draw_ms": round(g["draw_ms_mean"], 1), "swap_ms": round(g["swap_ms_mean"], 1),
                  "still_complete": s["complete"], "still_complete_ms": round(s["complete_ms"])}))
PY
done
