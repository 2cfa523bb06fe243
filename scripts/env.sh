# Source this file for an interactive shell in the development workspace:  . scripts/env.sh
# It activates .venv (a ROS 2 prefix), keeps DDS on this machine and names the RMW.
_tifs_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)"
export VIRTUAL_ENV="${TIFS_VENV:-$_tifs_root/.venv}"
case ":$PATH:" in *":$VIRTUAL_ENV/bin:"*) ;; *) export PATH="$VIRTUAL_ENV/bin:$PATH" ;; esac
export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# Nothing leaves the machine; pick a domain of your own to keep parallel rigs apart.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-42}"
# User data over UDP loopback, never Fast DDS shared memory (tifs_vss/io/dds_transport.py says why).
export FASTDDS_DEFAULT_PROFILES_FILE="${FASTDDS_DEFAULT_PROFILES_FILE:-$_tifs_root/tifs_vss/io/fastdds_profile.xml}"
export PYTHONUNBUFFERED=1
unset _tifs_root
