#!/usr/bin/env bash
# Regenerates docs/recording.png: a run's Rerun recording in the real Rerun viewer (rerun-sdk's own
# binary), rendered headless, 1400x900: the 3D view (hull, path so far, thrust arrows) beside the
# Pose plots, time cursor at TIME_S, paused.
#
# Needs, besides `make setup` (the simulator and .venv):
#   Debian 12:  apt-get install -y mesa-vulkan-drivers
#   (Mesa's lavapipe, a software Vulkan driver; it pulls in libvulkan1). No GPU, X server or Xvfb:
#   the viewer runs `--headless`, offscreen. This script installs nothing itself.
#
# Usage (from anywhere):
#   docs/make_screenshot.sh              # runs $SCENARIO into a temporary folder, renders it
#   (paths given relative are relative to where you call it)
#   docs/make_screenshot.sh RUN_DIR      # renders RUN_DIR/recording.rrd of an existing run
# Environment: SCENARIO (default scenarios/cs1_sway_100mm.yaml), TIME_S (default 3: the sway pair
# still pushes hard and the path has begun), OUT (default docs/recording.png).
# The viewer listens on 127.0.0.1 only (a free port) and is ended when the picture is taken;
# Rerun's analytics stay off (the viz package runs `rerun analytics disable` if they are on).
set -euo pipefail
# RUN_DIR, OUT and SCENARIO given relative are taken from where the script is called.
abspath() { case "$1" in /*) printf '%s' "$1" ;; *) printf '%s/%s' "$PWD" "$1" ;; esac; }
[ $# -ge 1 ] && set -- "$(abspath "$1")"
[ -n "${OUT:-}" ] && OUT=$(abspath "$OUT")
[ -n "${SCENARIO:-}" ] && SCENARIO=$(abspath "$SCENARIO")
cd "$(dirname "$0")/.."

SCENARIO=${SCENARIO:-scenarios/cs1_sway_100mm.yaml}
TIME_S=${TIME_S:-3}
OUT=${OUT:-docs/recording.png}
PY=.venv/bin/python

if [ ! -x "$PY" ] || [ ! -x .venv/bin/auvsim ]; then
  echo "make_screenshot: no .venv with auvsim: run 'make setup' first" >&2
  exit 1
fi

if [ $# -ge 1 ]; then
  run_dir=$1
else
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  run_dir=$(timeout 300 .venv/bin/auvsim run "$SCENARIO" --runs-dir "$tmp" --print-run-dir --quiet | tail -n 1)
fi
if [ ! -f "$run_dir/recording.rrd" ]; then
  echo "make_screenshot: $run_dir/recording.rrd: no recording" >&2
  exit 1
fi

timeout 180 "$PY" -m viz.screenshot "$run_dir" --out "$OUT" --time "$TIME_S" --size 1400x900 --tab Pose
