#!/usr/bin/env bash
# Makes the pictures of docs/ from shipped scenarios' runs: each run's Rerun recording in the real
# Rerun viewer (rerun-sdk's own binary), rendered headless, the time cursor at a chosen time, paused:
# the 3D view (camera following the vehicle) and the top-down view beside the Pose plots.
#
#   docs/recording.png       scenarios/poi_survey.yaml (the demo) at 450 s: mapping POI 1, the survey
#                            and POI 0 behind it (the README's picture)
#   docs/recording_cs1.png   scenarios/cs1_sway_100mm.yaml at 3 s: the sway pair pushing, the step begun
#   docs/plan_view.png       the demo's plan_view.png (auvsim.plots.plan_view), of the same run as
#                            docs/recording.png: the whole mission from above
#
# Needs, besides `make setup` (the simulator and .venv):
#   Debian 12:  apt-get install -y mesa-vulkan-drivers
#   (Mesa's lavapipe, a software Vulkan driver; it pulls in libvulkan1). No GPU, X server or Xvfb:
#   the viewer runs `--headless`, offscreen. This script installs nothing itself.
#
# Usage (from anywhere; paths given relative are relative to where you call it):
#   docs/make_screenshot.sh              # runs both scenarios into a temporary folder, renders both pictures
#   docs/make_screenshot.sh RUN_DIR      # renders RUN_DIR/recording.rrd of an existing run into $OUT
# Environment for the RUN_DIR form: TIME_S (default 450), OUT (default view.png), TAB (default Pose).
# The viewer listens on 127.0.0.1 only (a free port) and is ended when the picture is taken;
# Rerun's analytics stay off (the viz package runs `rerun analytics disable` if they are on).
set -euo pipefail
abspath() { case "$1" in /*) printf '%s' "$1" ;; *) printf '%s/%s' "$PWD" "$1" ;; esac; }
[ $# -ge 1 ] && set -- "$(abspath "$1")"
[ -n "${OUT:-}" ] && OUT=$(abspath "$OUT")
cd "$(dirname "$0")/.."
PY=.venv/bin/python
SIZE=1600x900

if [ ! -x "$PY" ] || [ ! -x .venv/bin/auvsim ]; then
  echo "make_screenshot: no .venv with auvsim: run 'make setup' first" >&2
  exit 1
fi

render() {  # render RUN_DIR TIME_S OUT TAB
  if [ ! -f "$1/recording.rrd" ]; then
    echo "make_screenshot: $1/recording.rrd: no recording" >&2
    exit 1
  fi
  timeout 240 "$PY" -m viz.screenshot "$1" --out "$3" --time "$2" --size "$SIZE" --tab "$4"
}

if [ $# -ge 1 ]; then
  render "$1" "${TIME_S:-450}" "${OUT:-view.png}" "${TAB:-Pose}"
  exit 0
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
run() {  # run SCENARIO [OPTION...] -> prints its run folder
  timeout 600 .venv/bin/auvsim run "$@" --runs-dir "$tmp" --print-run-dir --quiet | tail -n 1
}
demo=$(run scenarios/poi_survey.yaml)
render "$demo" 450 docs/recording.png Pose
if [ ! -f "$demo/plan_view.png" ]; then
  echo "make_screenshot: $demo/plan_view.png: the demo's run drew no plan view" >&2
  exit 1
fi
cp "$demo/plan_view.png" docs/plan_view.png
render "$(run scenarios/cs1_sway_100mm.yaml --no-plot)" 3 docs/recording_cs1.png Pose
