# Source this file for a shell with the project's ROS 2 environment:
#   source scripts/env.sh
# DDS stays on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST). Where ros2cli is not
# installed (the PyPI wheels), a small `ros2` shim (scripts/ros2cli/ros2) offers `ros2 run`,
# `ros2 topic echo` and `ros2 bag record|play|info` on the project's own tools.
_tti_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
# the canonical set and other built caches live in the checkout (make clean removes them)
export TTI_CACHE_DIR=${TTI_CACHE_DIR:-$_tti_root/build/cache}
export RMW_IMPLEMENTATION=${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}
# one BLAS thread per process: nodes and campaign workers run side by side on few cores, where
# threaded OpenBLAS slows small products tenfold, and one thread keeps float results repeatable
export OPENBLAS_NUM_THREADS=${OPENBLAS_NUM_THREADS:-1} OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
# TTI_INSTALL: the colcon install of the lane (install/, or install-compat/ for make test-compat)
_tti_install="$_tti_root/${TTI_INSTALL:-install}"
if [ ! -f "$_tti_install/setup.bash" ]; then
  echo "env.sh: $_tti_install/setup.bash is missing: run 'make setup' first" >&2
else
  _tti_u=$-; set +u
  # shellcheck disable=SC1091
  source "$_tti_install/setup.bash"
  case $_tti_u in *u*) set -u;; esac
  if ! command -v ros2 >/dev/null 2>&1; then export PATH="$_tti_root/scripts/ros2cli:$PATH"; fi
fi
unset _tti_root _tti_u _tti_install
