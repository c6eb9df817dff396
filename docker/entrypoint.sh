#!/usr/bin/env bash
# Entry point of the LocalNav images: source ROS 2 Jazzy, our message workspace and the Python
# environment, then start a launch file by name or run the given command.
#
#   entrypoint.sh                         start $LOCALNAV_LAUNCH (default: handheld)
#   entrypoint.sh quadruped odom_tf_source:=zed model_path:=/models/vlm/model.gguf
#   entrypoint.sh replay bag:=/bags/run1  any launch/<name>.launch.py, then its arguments
#   entrypoint.sh bash | localnav bag info /bags/run1    anything else runs as given
set -o pipefail

ROS_DISTRO="${ROS_DISTRO:-jazzy}"
LOCALNAV_ROOT="${LOCALNAV_ROOT:-/opt/localnav_ros}"
LOCALNAV_WS="${LOCALNAV_WS:-/opt/localnav_ws}"
LOCALNAV_VENV="${LOCALNAV_VENV:-/opt/localnav_venv}"
ZED_WS="${ZED_WS:-/opt/zed_ws}"   # the ZED wrapper workspace of Dockerfile.zed, where present

# ros:jazzy installs /opt/ros/jazzy/setup.bash; jetson-containers' source builds /opt/ros/jazzy/install/setup.bash.
ros_setup=""
for candidate in "/opt/ros/${ROS_DISTRO}/setup.bash" "/opt/ros/${ROS_DISTRO}/install/setup.bash"; do
    if [ -f "${candidate}" ]; then ros_setup="${candidate}"; break; fi
done
if [ -z "${ros_setup}" ]; then
    echo "entrypoint: no ROS 2 setup.bash under /opt/ros/${ROS_DISTRO}; is this a ros:${ROS_DISTRO} image?" >&2
    exit 1
fi
# shellcheck disable=SC1090
source "${ros_setup}"
# shellcheck disable=SC1091
source "${LOCALNAV_WS}/install/setup.bash"
# shellcheck disable=SC1091
source "${LOCALNAV_VENV}/bin/activate"
if [ -f "${ZED_WS}/install/setup.bash" ]; then
    # shellcheck disable=SC1091
    source "${ZED_WS}/install/setup.bash"
fi
set -e

name="${1:-${LOCALNAV_LAUNCH:-handheld}}"
launch_file="${LOCALNAV_ROOT}/launch/${name}.launch.py"
if [ -f "${launch_file}" ]; then
    [ "$#" -gt 0 ] && shift
    exec ros2 launch "${launch_file}" "$@"
fi
if [ "$#" -eq 0 ]; then
    echo "entrypoint: LOCALNAV_LAUNCH=${name} is not one of: $(cd "${LOCALNAV_ROOT}/launch" && ls ./*.launch.py | sed 's|./||; s|.launch.py||' | tr '\n' ' ')" >&2
    exit 2
fi
exec "$@"
