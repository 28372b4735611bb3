"""Keep DDS on this machine when told to.

``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` limits whom discovery talks to, but Fast DDS still binds its sockets
on every interface (a peer elsewhere that knows the address can discover the node and call its services). When
the range is LOCALHOST and Fast DDS is the middleware, ``stay_on_machine`` points ``FASTRTPS_DEFAULT_PROFILES_FILE``
at ``config/dds/fastdds_loopback.xml`` (loopback UDP and shared memory only) unless the user set a profile of
their own. Call it before ``rclpy.init``.
"""

from __future__ import annotations

import os

PROFILE_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"


def loopback_profile() -> str:
    from vistamp_ros.paths import config_dir

    return str(config_dir() / "dds" / "fastdds_loopback.xml")


def stay_on_machine(environ=os.environ) -> str | None:
    """Set the loopback profile in ``environ`` when discovery is LOCALHOST, the RMW is Fast DDS and no profile is
    set; returns the profile in use (None: none of ours)."""
    local = environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "").upper() == "LOCALHOST"
    fastdds = environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") == "rmw_fastrtps_cpp"
    if local and fastdds and not environ.get(PROFILE_VARIABLE):
        environ[PROFILE_VARIABLE] = loopback_profile()
    return environ.get(PROFILE_VARIABLE) if local and fastdds else None
