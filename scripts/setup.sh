#!/usr/bin/env bash
# Sets up mns-drake on a fresh Debian machine: the system packages headless
# rendering needs (Mesa's software rasteriser through EGL for VTK, through
# GLX on a virtual X display, Xvfb, for Drake's GL engine) and Graphviz,
# Chromium (the test of the Meshcat replay in a real browser), then a virtual
# environment in .venv with the package and its test extra.
set -euo pipefail
cd "$(dirname "$0")/.."

need=()
for pkg in libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 libglx-mesa0 \
           libopengl0 xvfb graphviz chromium; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if [ ${#need[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}"
fi

PYTHON=${PYTHON:-python3.11}
[ -x .venv/bin/python ] || "$PYTHON" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -e ".[test]"
