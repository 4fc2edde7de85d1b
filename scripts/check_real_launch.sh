#!/usr/bin/env bash
# Copyright 2026 mmdff_ros maintainers
# SPDX-License-Identifier: MIT
#
# Check the tracker as a ROS user starts it, with the real launch tools: `ros2 run mmdff_ros
# tracker --ros-args --params-file <installed tracker.yaml>` and `ros2 launch mmdff_ros
# tracker.launch.py`, each fed by scripts/benchmark_node.py's camera process, and `ros2 launch
# mmdff_ros camera_tracker.launch.py camera:=realsense|openni2|astra` with stand-in driver
# packages (scripts/check_real_launch_drivers.py). CI tests the launch files against stand-ins
# of the launch API only (test/test_launch_file.py).
#
# launch, launch_ros, ros2launch and ros2cli have no wheel, so this needs their sources (jazzy
# branch) in SOURCES: launch/ (ros2/launch), launch_ros/ (ros2/launch_ros), ros2cli/
# (ros2/ros2cli) and rcl_interfaces/ (ros2/rcl_interfaces, for composition_interfaces), e.g.
#   git clone -b jazzy --depth 1 <ros2/launch on GitHub> SOURCES/launch   (and the other three)
# It installs them beside the venv's rclpy (pip --target, not into the venv), builds
# composition_interfaces and this package with colcon into OUT, then runs the checks.
#   scripts/check_real_launch.sh SOURCES [OUT] [-- benchmark_node options]
#   (OUT default build/real_launch; VENV default $MMDFF_VENV or .venv; e.g. `-- --loops 2`;
#   CHECKS='ros2-run ros2-launch camera_tracker' by default, a subset runs only those)
# Re-runs reuse OUT's installs except this package's, which is rebuilt every time.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
SRC=$(cd "${1:?usage: $0 SOURCES [OUT] [-- benchmark_node options]}" && pwd)
shift
OUT=build/real_launch
if [ $# -gt 0 ] && [ "$1" != -- ]; then OUT=$1; shift; fi
[ "${1:-}" = -- ] && shift
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
VENV=$(cd "${MMDFF_VENV:-.venv}" && pwd)
export PATH="$VENV/bin:$PATH"
log() { echo "check_real_launch: $*" >&2; }
for dir in launch/launch launch_ros/launch_ros launch_ros/ros2launch ros2cli/ros2cli \
           rcl_interfaces/composition_interfaces; do
  [ -d "$SRC/$dir" ] || { log "$SRC/$dir is missing (see the header of $0)"; exit 1; }
done

# 1. The pure-Python launch tools and the ros2 CLI, without their dependencies (the venv has
#    rclpy, PyYAML, lark, ...; osrf-pycommon is the one that comes from PyPI).
if [ ! -f "$OUT/site/.installed" ]; then
  log "installing launch, launch_ros, ros2launch, ros2cli into $OUT/site"
  rm -rf "$OUT/site"
  pip install -q --target "$OUT/site" --no-deps --no-build-isolation \
    "$SRC/launch/launch" "$SRC/launch/launch_xml" "$SRC/launch/launch_yaml" \
    "$SRC/launch_ros/launch_ros" "$SRC/launch_ros/ros2launch" \
    "$SRC/ros2cli/ros2cli" "$SRC/ros2cli/ros2pkg" "$SRC/ros2cli/ros2run" osrf-pycommon==2.0.2
  touch "$OUT/site/.installed"
fi

# 2. composition_interfaces (launch_ros imports it), built like test/interfaces: the wheels'
#    exported targets name the include folders of the Python they were built with.
colcon_build() {  # NAME BASE_PATH
  colcon --log-base "$OUT/$1/log" build --base-paths "$2" --build-base "$OUT/$1/build" \
    --install-base "$OUT/$1/install" --merge-install --event-handlers console_direct- \
    --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$VENV/bin/python" \
    -DPython3_FIND_VIRTUALENV=ONLY > "$OUT/$1.log" 2>&1 \
    || { tail -30 "$OUT/$1.log" >&2; log "colcon build of $1 failed ($OUT/$1.log)"; exit 1; }
}
export CMAKE_PREFIX_PATH="$VENV" AMENT_PREFIX_PATH="$VENV"
if [ ! -f "$OUT/interfaces/install/.built" ]; then
  log "building composition_interfaces (minutes)"
  rm -rf "$OUT/interfaces" "$OUT/interfaces_src"
  mkdir -p "$OUT/interfaces_src"
  cp -r "$SRC/rcl_interfaces/composition_interfaces" "$OUT/interfaces_src/"
  sed -i "/^find_package(rcl_interfaces REQUIRED)/a include($ROOT/test/interfaces/wheel_python_includes.cmake)" \
    "$OUT/interfaces_src/composition_interfaces/CMakeLists.txt"
  colcon_build interfaces "$OUT/interfaces_src"
  touch "$OUT/interfaces/install/.built"
fi

# 3. This package, from a copy of the work tree (tracked and untracked files, not the ignored).
log "colcon build of mmdff_ros"
rm -rf "$OUT/ws"
mkdir -p "$OUT/ws/src/mmdff_ros"
git ls-files -co --exclude-standard -z | while IFS= read -r -d '' f; do
  [ -L "$f" ] || printf '%s\0' "$f"  # a link (a work tree's build -> ...) would be followed
done | xargs -0 cp --parents -t "$OUT/ws/src/mmdff_ros"
colcon_build ws "$OUT/ws/src"

# 4. The environment `source install/setup.bash` gives on a ROS machine, plus the launch tools.
# shellcheck disable=SC1091
set +u; source "$OUT/ws/install/setup.bash"; set -u
PY=$("$VENV/bin/python" -c 'import sys; print(f"python{sys.version_info[0]}.{sys.version_info[1]}")')
export PYTHONPATH="$OUT/site:$OUT/interfaces/install/lib/$PY/site-packages:$PYTHONPATH"
export PATH="$OUT/site/bin:$PATH"
# pip --target puts the packages' share/ (ament index markers, launch's substitution grammar)
# under site/
export AMENT_PREFIX_PATH="$AMENT_PREFIX_PATH:$OUT/interfaces/install:$OUT/site"
unset FASTRTPS_DEFAULT_PROFILES_FILE FASTDDS_DEFAULT_PROFILES_FILE  # out of the box
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-$((RANDOM % 100 + 101))}
cd "$OUT"  # nothing from the source tree: the installed package only
status=0
CHECKS=${CHECKS:-ros2-run ros2-launch camera_tracker}
bench() {  # NAME benchmark_node options...
  log "$1 (load $(cut -d' ' -f1 /proc/loadavg))"
  "$VENV/bin/python" "$ROOT/scripts/benchmark_node.py" --output "$OUT/$1" --json "$OUT/$1.json" \
    "${@:2}" || status=1
}
# ros2 run with the installed parameters file, as the README shows; the launch file with its
# default params_file (that same file)
[[ " $CHECKS " == *" ros2-run "* ]] && bench ros2-run --start ros2-run \
  --params-file "$OUT/ws/install/share/mmdff_ros/config/tracker.yaml" "$@"
[[ " $CHECKS " == *" ros2-launch "* ]] && bench ros2-launch --start ros2-launch "$@"
[[ " $CHECKS " == *" camera_tracker "* ]] || exit $status

# camera_tracker.launch.py for each camera, with stand-in driver packages that provide the real
# drivers' launch file names, log the arguments they were given and play a seq2bag recording
# (90 frames) on the driver's topic names: the include, its arguments, the tracker's remaps and
# the profile in both processes.
log "camera_tracker.launch.py with stand-in drivers"
PREFIX="$OUT/fake_drivers"
rm -rf "$PREFIX"
"$VENV/bin/python" "$ROOT/scripts/check_real_launch_drivers.py" "$PREFIX"
export AMENT_PREFIX_PATH="$PREFIX:$AMENT_PREFIX_PATH"
for camera in realsense openni2 astra; do
  log "camera_tracker.launch.py camera:=$camera (load $(cut -d' ' -f1 /proc/loadavg))"
  "$VENV/bin/python" "$ROOT/scripts/check_real_launch_drivers.py" --listen "$OUT/$camera.status" &
  listener=$!
  # its own process group, stopped as Ctrl-C in a terminal stops it (a background job of a
  # script ignores a SIGINT sent to it alone)
  setsid ros2 launch mmdff_ros camera_tracker.launch.py camera:=$camera \
    initial_bbox:="$(cat "$PREFIX/box")" > "$OUT/$camera.launch.log" 2>&1 &
  launcher=$!
  wait $listener || true
  kill -INT -- -$launcher
  for _ in $(seq 40); do kill -0 $launcher 2>/dev/null || break; sleep 0.5; done
  if kill -0 $launcher 2>/dev/null; then
    log "$camera: ros2 launch had to be sent SIGTERM"
    kill -TERM -- -$launcher
  fi
  wait $launcher || true
  read -r answered tracking < "$OUT/$camera.status" || answered=0
  grep -h "stand-in\|Fast DDS profile" "$OUT/$camera.launch.log" | sed 's/^/  /' >&2
  log "$camera: $answered of 90 frames answered, $tracking of them tracking"
  [ "${tracking:-0}" -gt 0 ] || status=1
done
exit $status
