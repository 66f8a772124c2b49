"""The Fast DDS profiles the bringup ships: ``share/vbi_bringup/config/fastdds_profiles.xml``.

Fast DDS caps each DataWriter's and DataReader's history at 5000 samples by default, whatever
depth the code's QoS asks for; the shipped default profiles raise the resource limits to the
depths of :mod:`vbi_ros.qos`, and give the participants a larger shared-memory transport and the
writers a 0.1 s heartbeat, so that a reader descheduled on a busy machine loses no sample (the
file's comment has the measurement). Fast DDS reads the file named by ``FASTRTPS_DEFAULT_PROFILES_FILE``
(Fast DDS 2.x, ROS 2 Jazzy; ``FASTDDS_DEFAULT_PROFILES_FILE`` from Fast DDS 3 on) when a process
creates its first participant. ``RMW_FASTRTPS_USE_QOS_FROM_XML`` stays unset, so history,
reliability and durability remain the code's.
"""

from __future__ import annotations

import os
from collections.abc import MutableMapping
from pathlib import Path

__all__ = ["PROFILES_ENV", "PROFILES_FILE", "profiles_file", "use_profiles"]

#: The file, in the package's ``share/…/config`` (and in the source tree's ``config/``).
PROFILES_FILE = "fastdds_profiles.xml"
#: The environment variables Fast DDS reads it from (2.x, then 3.x).
PROFILES_ENV = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")


def profiles_file() -> Path:
    """The shipped profiles: the installed package's share directory, else the source tree's."""
    try:
        from ament_index_python.packages import get_package_share_directory

        installed = Path(get_package_share_directory("vbi_bringup")) / "config" / PROFILES_FILE
        if installed.is_file():
            return installed
    except (ImportError, LookupError, OSError, ValueError):  # no ament index, not installed
        pass
    return Path(__file__).resolve().parents[1] / "config" / PROFILES_FILE


def use_profiles(env: MutableMapping[str, str] | None = None) -> str:
    """Point Fast DDS at the shipped profiles, unless the user's environment names a file
    already (that one is kept). Call before the process's first participant (``rclpy.init``).
    Returns the file Fast DDS will read."""
    env = os.environ if env is None else env
    own = next((env[k] for k in PROFILES_ENV if env.get(k)), None)
    path = own or str(profiles_file())
    for key in PROFILES_ENV:
        env.setdefault(key, path)
    return path
