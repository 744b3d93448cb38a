#!/usr/bin/env bash
# Build the ROS 2 packages with colcon against the venv underlay. Called by `make setup`.
# --symlink-install: Python sources are used in place, so editing a module needs no rebuild.
set -eo pipefail
cd "$(dirname "$0")/.."
VENV=${VENV:-.venv}
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
mkdir -p build
touch "$VENV/COLCON_IGNORE"
# shellcheck disable=SC1091
source "$VENV/local_setup.sh"
if ! colcon --log-base log build --symlink-install --base-paths src tti_msgs tti_ros tti_sensor_sim tti_estimator tti_bringup \
      --event-handlers console_cohesion- summary- status- --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$PWD/$VENV/bin/python" >build/colcon.log 2>&1; then
  grep -m3 -E "CMake Error|error:|Error|Failed" build/colcon.log >&2 || tail -n 20 build/colcon.log >&2
  echo "build: colcon build failed; see build/colcon.log" >&2
  exit 1
fi
echo "build: packages built into install/"
