#!/bin/sh
# Creates the Python venv of the ROS 2 interop test (build dir, not the system) with the PyPI
# cyclonedds package. Never fails the build: without it the interop test skips and says why.
venv="$1"
if [ -x "$venv/bin/python3" ] && "$venv/bin/python3" -c "import cyclonedds" 2>/dev/null; then exit 0; fi
python=/usr/bin/python3
[ -x "$python" ] || python=python3
if ! "$python" -m venv "$venv"; then echo "setup_python_venv: python3 -m venv failed (install python3-venv)"; exit 0; fi
"$venv/bin/pip" install --quiet --disable-pip-version-check "cyclonedds==11.0.1" ||
  echo "setup_python_venv: pip could not install cyclonedds: the interop test will skip"
exit 0
