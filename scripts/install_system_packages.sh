#!/usr/bin/env bash
# Installs the Debian 12 packages auvsim needs, if any is missing. As root it runs apt-get;
# otherwise it prints the exact command to run and fails.
set -euo pipefail
packages=(build-essential cmake ninja-build pkg-config libmujoco-dev libqhull-dev libeigen3-dev
          nlohmann-json3-dev libgtest-dev iproute2 util-linux python3-venv python3-dev
          mesa-vulkan-drivers)  # software Vulkan: the headless Rerun render test and docs/make_screenshot.sh
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# python3-venv is only needed when the python3 in use cannot make a venv by itself.
if [[ " ${missing[*]} " == *" python3-venv "* ]] && python3 -c 'import venv, ensurepip' 2>/dev/null; then
  missing=("${missing[@]/python3-venv}")
fi
# python3-dev (Python.h, for mypyc's build of the autopilot core) likewise, when the python3 in
# use brings its own headers.
if [[ " ${missing[*]} " == *" python3-dev "* ]] && \
   python3 -c 'import os, sysconfig, sys; sys.exit(not os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")))'; then
  missing=("${missing[@]/python3-dev}")
fi
missing=($(printf '%s\n' "${missing[@]}" | grep -v '^$' || true))
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
  echo "Missing system packages. Run:" >&2
  echo "  sudo apt-get update && sudo apt-get install -y ${missing[*]}" >&2
  exit 1
fi
echo "Installing system packages: ${missing[*]}"
apt-get update -q
DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${missing[@]}"
