"""The ROS 2 packages under src/ and what each may depend on (ARCHITECTURE.md, "ROS packages").

- ``vbi_core`` depends on no package of the project (and imports no ROS 2 package);
- ``vbi_ros`` (the nodes' shared helpers) on ``vbi_core`` only;
- the node packages ``vbi_sim_node``, ``vbi_identify_node``, ``vbi_tools`` on ``vbi_ros``,
  ``vbi_core`` and ``vbi_interfaces``, never on one another;
- ``vbi_bringup`` puts the pipeline together: besides those it may depend on the node packages
  (its launch file starts them, ``vbi_demo`` runs their node classes in one process), and no
  package depends on it.

"Depends" is both a ``package.xml`` dependency and a Python import (static, in any ``.py`` file of
the package, launch files included); every project package a package imports or launches must
also be declared in its ``package.xml``.
"""

from __future__ import annotations

import ast
import importlib.metadata
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

SRC = Path(__file__).parents[1] / "src"
NODES = {"vbi_sim_node", "vbi_identify_node", "vbi_tools"}
ALLOWED: dict[str, set[str]] = {
    "vbi_core": set(),
    "vbi_interfaces": set(),
    "vbi_ros": {"vbi_core"},
    **{n: {"vbi_ros", "vbi_core", "vbi_interfaces"} for n in NODES},
    "vbi_bringup": {"vbi_ros", "vbi_core", "vbi_interfaces", *NODES},
}
ROS_PYTHON = ("rclpy", "rcl_interfaces", "builtin_interfaces", "launch", "launch_ros")


def _packages() -> list[str]:
    return sorted(p.parent.name for p in SRC.glob("*/package.xml"))


def _declared(pkg: str) -> set[str]:
    root = ET.parse(SRC / pkg / "package.xml").getroot()
    tags = ("depend", "exec_depend", "build_depend", "build_export_depend")
    return {e.text.strip() for tag in tags for e in root.iter(tag) if e.text}


def _imports(pkg: str) -> dict[str, set[str]]:
    """Top-level modules each ``.py`` file of ``pkg`` imports, and the packages it launches."""
    out: dict[str, set[str]] = {}
    for path in sorted((SRC / pkg).rglob("*.py")):
        names: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
            elif (
                isinstance(node, ast.keyword)
                and node.arg == "package"
                and isinstance(node.value, ast.Constant)
            ):
                names.add(str(node.value.value))  # launch_ros.actions.Node(package=...)
        out[str(path.relative_to(SRC))] = names
    return out


def test_every_package_is_known_to_the_rule() -> None:
    assert set(_packages()) == set(ALLOWED)


@pytest.mark.parametrize("pkg", sorted(ALLOWED))
def test_a_package_depends_only_on_what_the_rule_allows(pkg: str) -> None:
    project = set(ALLOWED)
    declared = _declared(pkg) & project
    assert declared <= ALLOWED[pkg], f"{pkg}/package.xml declares {sorted(declared - ALLOWED[pkg])}"
    for path, names in _imports(pkg).items():
        used = (names & project) - {pkg}
        assert used <= ALLOWED[pkg], f"{path} imports or launches {sorted(used - ALLOWED[pkg])}"
        assert used <= declared, f"{path} uses {sorted(used - declared)}, not in {pkg}/package.xml"
    if pkg == "vbi_core":
        ros = {n for names in _imports(pkg).values() for n in names if n.startswith(ROS_PYTHON)}
        assert not ros, f"vbi_core imports ROS 2 packages: {sorted(ros)}"


def test_no_package_depends_on_bringup() -> None:
    for pkg in set(ALLOWED) - {"vbi_bringup"}:
        assert "vbi_bringup" not in _declared(pkg)
        for path, names in _imports(pkg).items():
            assert "vbi_bringup" not in names, path


def test_bringups_config_is_the_cores_built_in_default() -> None:
    from vbi_core.config.files import default_config_path

    copy = SRC / "vbi_bringup" / "config" / "default_scenario.yaml"
    assert copy.read_bytes() == default_config_path().read_bytes(), (
        f"{copy} differs from vbi_core's built-in default: cp {default_config_path()} {copy}"
    )


@pytest.mark.parametrize("pkg", [p for p in _packages() if (SRC / p / "setup.py").is_file()])
def test_every_package_is_installed_with_its_console_scripts(pkg: str) -> None:
    dist = importlib.metadata.distribution(pkg)  # bootstrap.sh installs each src/ package, editable
    declared = dict(re.findall(r'"(\w+) = ([\w.]+:\w+)"', (SRC / pkg / "setup.py").read_text()))
    installed = {ep.name: ep for ep in dist.entry_points if ep.group == "console_scripts"}
    if (SRC / pkg / "pyproject.toml").is_file():
        return  # its scripts are declared there (vbi_core's vbi)
    assert {k: ep.value for k, ep in installed.items()} == declared
    for ep in installed.values():
        assert callable(ep.load())


#: Python modules outside the ROS 2 message packages → their rosdep keys.
ROSDEP_KEYS = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "lz4": "python3-lz4",
}
#: Runtime dependencies without a rosdep key: named in a package.xml comment and in the README.
NO_ROSDEP_KEY = {"rosbags"}


@pytest.mark.parametrize("pkg", sorted(set(ALLOWED) - {"vbi_interfaces"}))
def test_every_runtime_dependency_is_declared_in_package_xml(pkg: str) -> None:
    declared = _declared(pkg)
    xml = (SRC / pkg / "package.xml").read_text()
    readme = (SRC.parent / "README.md").read_text()
    for path, names in _imports(pkg).items():
        if "/launch/" in path:
            continue  # launch files: launch, launch_ros (part of any ROS 2 install that launches)
        for name in names:
            if name.endswith(("_msgs", "_srvs", "_interfaces")) or name in {"rclpy"}:
                assert name in declared, f"{path} imports {name}, not in {pkg}/package.xml"
            elif name in ROSDEP_KEYS:
                assert ROSDEP_KEYS[name] in declared, f"{path} imports {name}: {ROSDEP_KEYS[name]}"
            elif name in NO_ROSDEP_KEY:
                assert f"<!-- {name} " in xml, f"{pkg}/package.xml must say how {name} is installed"
                assert f"pip install {name}" in readme
