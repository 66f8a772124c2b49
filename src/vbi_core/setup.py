"""vbi_core: plain setuptools metadata (read by pip and by colcon's ament_python build type).

The metadata lives here, not in pyproject.toml, so that the setuptools of a standard ROS 2 Jazzy
install (Ubuntu 24.04: 68.x) and colcon-python-setup-py both read it.
"""

from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "vbi_core"

setup(
    name=PACKAGE,
    version="0.1.0",
    description="Drive-by bridge damping identification: half-car, FE beam, Wilson-theta, VBI (no ROS)",
    long_description=(Path(__file__).resolve().parent / "README.md").read_text(encoding="utf-8"),
    long_description_content_type="text/markdown",
    license="Apache-2.0",
    python_requires=">=3.11",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*"]),
    package_data={PACKAGE: ["py.typed"], f"{PACKAGE}.data": ["*.yaml", "*.msg"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    install_requires=["numpy>=1.26", "scipy>=1.11", "PyYAML>=6", "rosbags>=0.11"],
    entry_points={"console_scripts": ["vbi = vbi_core.cli:main"]},
    zip_safe=False,
    maintainer="vbi developers",
    maintainer_email="dev@vbi.local",
)
