"""ament_python package vbi_ros (see package.xml)."""

import os

from setuptools import setup

PACKAGE = "vbi_ros"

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
    description="ROS 2 helpers shared by the vbi nodes: entry point and spinning, QoS profiles, "
    "parameters, type watch, time stamps",
    license="Apache-2.0",
)
