"""ament_python package vbi_bringup (see package.xml)."""

import os
from glob import glob

from setuptools import setup

PACKAGE = "vbi_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=[PACKAGE],
    package_data={PACKAGE: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        (os.path.join("share", PACKAGE), ["package.xml"]),
        (os.path.join("share", PACKAGE, "launch"), glob("launch/*.launch.py")),
        # a copy of vbi_core's built-in default (tests/test_ros_packages.py keeps them equal)
        # and the Fast DDS profiles the launch file and vbi_demo load
        (os.path.join("share", PACKAGE, "config"), glob("config/*.yaml") + glob("config/*.xml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="vbi developers",
    maintainer_email="dev@vbi.local",
    description="Bringup of the vbi pipeline: the launch file and the one-process demo",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "vbi_demo = vbi_bringup.demo:main",
        ],
    },
)
