"""ament_python package vbi_tools (see package.xml)."""

import os

from setuptools import setup

PACKAGE = "vbi_tools"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=[PACKAGE],
    package_data={PACKAGE: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        (os.path.join("share", PACKAGE), ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="vbi developers",
    maintainer_email="dev@vbi.local",
    description="Tools of the vbi pipeline: recorder (every topic to rosbag2), player, fleet monitor",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "vbi_recorder = vbi_tools.recorder:main",
            "vbi_player = vbi_tools.player:main",
            "vbi_monitor = vbi_tools.monitor:main",
        ],
    },
)
