#!/usr/bin/env bash
# Build the test-only interface packages under test/interfaces (vision_msgs' Detection2DArray
# family and tf2_msgs' TFMessage, which have no wheel) with colcon, into
# build/test_interfaces/install, which test/conftest.py makes importable. Rebuilds only when
# the definitions, requirements-test.txt or this script change (a stamp in the install); the
# first build takes minutes (6.5 min for vision_msgs on a busy 2-core machine).
#   scripts/build_test_interfaces.sh [VENV]   (default: $MMDFF_VENV or .venv)
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=$(cd "${1:-${MMDFF_VENV:-.venv}}" && pwd)
OUT="$PWD/build/test_interfaces"
stamp="$OUT/install/.mmdff-built"
want=$( (find test/interfaces -type f | sort | xargs cat; cat "$0" requirements-test.txt
         "$VENV/bin/python" -V) | sha256sum | cut -d' ' -f1)
if [ "$(cat "$stamp" 2>/dev/null)" = "$want" ]; then
  exit 0
fi
for tool in cmake gcc g++; do
  command -v "$tool" >/dev/null || { echo "build_test_interfaces: $tool is needed" >&2; exit 1; }
done
rm -rf "$OUT"
mkdir -p "$OUT"
# The message wheels install their CMake configs, libraries and generators into the venv prefix.
export PATH="$VENV/bin:$PATH"
export CMAKE_PREFIX_PATH="$VENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export AMENT_PREFIX_PATH="$VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
if ! "$VENV/bin/colcon" --log-base "$OUT/log" build --base-paths test/interfaces \
     --build-base "$OUT/build" --install-base "$OUT/install" --merge-install \
     --event-handlers console_direct- \
     --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$VENV/bin/python" \
     -DPython3_FIND_VIRTUALENV=ONLY > "$OUT/build.log" 2>&1; then
  tail -40 "$OUT/build.log" >&2
  echo "build_test_interfaces: colcon build failed (log: $OUT/build.log)" >&2
  exit 1
fi
echo "$want" > "$stamp"
