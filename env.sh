# Source this file (`. ./env.sh`) to put RABBIT's environment on this shell's path:
# the project venv with ROS 2 Jazzy (PyPI wheels), Pinocchio and mcap, and the colcon
# workspace overlay (rabbit_ws/install). `--no-overlay` skips the workspace (the build
# itself uses that).
_rabbit_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
if [ ! -x "$_rabbit_root/.venv/bin/python" ]; then
  echo "env.sh: no environment yet; run 'make build' first" >&2
  return 1 2>/dev/null || exit 1
fi
export VIRTUAL_ENV="$_rabbit_root/.venv"
case ":$PATH:" in *":$VIRTUAL_ENV/bin:"*) ;; *) export PATH="$VIRTUAL_ENV/bin:$PATH" ;; esac
# The venv is the ROS "underlay": prefix paths for ament and CMake.
case ":${AMENT_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *) export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;; esac
case ":${CMAKE_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *) export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}" ;; esac
case ":${LD_LIBRARY_PATH:-}:" in *":$VIRTUAL_ENV/lib:"*) ;; *) export LD_LIBRARY_PATH="$VIRTUAL_ENV/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" ;; esac
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# Runtime files of ROS logging and matplotlib stay in the repository too (unless set).
export ROS_LOG_DIR="${ROS_LOG_DIR:-$_rabbit_root/out/ros_log}"
export MPLCONFIGDIR="${MPLCONFIGDIR:-$_rabbit_root/.cache/matplotlib}"
export ROS_DISTRO=jazzy
export ROS_VERSION=2
export ROS_PYTHON_VERSION=3
# Keep DDS on this machine unless asked (README, "Network"; rabbit_runtime/network.py): Fast DDS
# bound to loopback and shared memory by the project's profile (LOCALHOST discovery alone still
# binds every interface); RABBIT_DDS_PROFILE=off (or your own FASTRTPS_DEFAULT_PROFILES_FILE)
# to run across machines.
_rabbit_profile="$_rabbit_root/rabbit_ws/src/rabbit_runtime/config/fastdds_loopback.xml"
if [ "${RABBIT_DDS_PROFILE:-on}" != "off" ] && [ -z "${FASTRTPS_DEFAULT_PROFILES_FILE:-}" ] && [ -f "$_rabbit_profile" ]; then
  export FASTRTPS_DEFAULT_PROFILES_FILE="$_rabbit_profile"
fi
if [ "$(basename "${FASTRTPS_DEFAULT_PROFILES_FILE:-}")" = "fastdds_loopback.xml" ]; then
  export ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT   # the profile confines; rmw's LOCALHOST mode re-binds every interface
else
  export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
fi
unset _rabbit_profile
if [ "${1:-}" != "--no-overlay" ] && [ -f "$_rabbit_root/rabbit_ws/install/setup.sh" ]; then
  # colcon's setup.sh expects COLCON_CURRENT_PREFIX when sourced from elsewhere.
  COLCON_CURRENT_PREFIX="$_rabbit_root/rabbit_ws/install" . "$_rabbit_root/rabbit_ws/install/setup.sh"
fi
# tools/bin: the `rabbit` command, and a `ros2 run` stand-in (ros2cli has no wheels). Appended, so
# a real ros2 earlier on the PATH wins.
case ":$PATH:" in *":$_rabbit_root/tools/bin:"*) ;; *) export PATH="$PATH:$_rabbit_root/tools/bin" ;; esac
unset _rabbit_root
