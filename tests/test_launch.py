"""The launch file (for full ROS 2 installs; `launch` is not on PyPI) is checked against stubs of
`launch`/`launch_ros`: every node it starts is an installed console script, and every parameter
it passes is one the node declares."""

from __future__ import annotations

import importlib.metadata
import importlib.util
import sys
import types
from pathlib import Path
from typing import Any

import pytest

BRINGUP = Path(__file__).parents[1] / "src" / "vbi_bringup"
LAUNCH_FILE = BRINGUP / "launch" / "pipeline.launch.py"


class _Recorded:
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.args, self.kwargs = args, kwargs


def _load_with_stubs(monkeypatch: pytest.MonkeyPatch) -> Any:
    mods = {
        "launch": {"LaunchDescription": _Recorded},
        "launch.actions": {"DeclareLaunchArgument": _Recorded},
        "launch.substitutions": {"LaunchConfiguration": _Recorded, "PathJoinSubstitution": _Recorded},
        "launch_ros": {},
        "launch_ros.actions": {"Node": _Recorded},
        "launch_ros.substitutions": {"FindPackageShare": _Recorded},
    }
    for name, attrs in mods.items():
        m = types.ModuleType(name)
        for k, v in attrs.items():
            setattr(m, k, v)
        monkeypatch.setitem(sys.modules, name, m)
    spec = importlib.util.spec_from_file_location("pipeline_launch", LAUNCH_FILE)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.generate_launch_description()


def test_launch_file_starts_installed_nodes_with_parameters_they_declare(
    monkeypatch: pytest.MonkeyPatch, context: Any, tmp_path: Path
) -> None:
    monkeypatch.chdir(tmp_path)  # the recorder creates its default bag under ./bags
    desc = _load_with_stubs(monkeypatch)
    (actions,) = desc.args
    nodes = [a for a in actions if "executable" in a.kwargs]
    assert {(n.kwargs["package"], n.kwargs["executable"]) for n in nodes} == {
        ("vbi_sim_node", "vbi_sim_node"),
        ("vbi_identify_node", "vbi_identify_node"),
        ("vbi_tools", "vbi_recorder"),
    }
    scripts = {ep.name: ep for ep in importlib.metadata.entry_points(group="console_scripts")}
    for node in nodes:
        ep = scripts[node.kwargs["executable"]]
        main = ep.load()
        module = sys.modules[main.__module__]
        cls = {
            "vbi_sim_node": "SimNode",
            "vbi_identify_node": "IdentifyNode",
            "vbi_recorder": "RecorderNode",
        }[node.kwargs["executable"]]
        instance = getattr(module, cls)(context=context, parameter_overrides=[])
        try:
            for group in node.kwargs["parameters"]:
                for key in group:
                    assert instance.has_parameter(key), f"{cls} does not declare {key!r}"
        finally:
            if hasattr(instance, "stop"):
                instance.stop()
            if hasattr(instance, "close"):
                instance.close()
            instance.destroy_node()


def test_the_launch_files_default_config_is_the_installed_default_parameter_file(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    desc = _load_with_stubs(monkeypatch)
    (actions,) = desc.args
    (config,) = [a for a in actions if a.args == ("config",)]
    (parts,) = config.kwargs["default_value"].args
    share, *rest = parts
    assert share.args == ("vbi_bringup",)  # FindPackageShare("vbi_bringup")
    assert (BRINGUP / Path(*rest)).is_file()
    # installed as share/vbi_bringup/<rest> by setup.py
    assert _INSTALLS_CONFIG in (BRINGUP / "setup.py").read_text()


_INSTALLS_CONFIG = '(os.path.join("share", PACKAGE, "config"), glob("config/*.yaml") + glob("config/*.xml"))'


def test_every_node_process_reads_the_shipped_fast_dds_profiles(monkeypatch: pytest.MonkeyPatch) -> None:
    """``fastdds_profiles`` (default: the installed share/vbi_bringup/config/fastdds_profiles.xml)
    is given to every node process as FASTRTPS_DEFAULT_PROFILES_FILE (Fast DDS 2.x, Jazzy); the
    code's QoS still applies (RMW_FASTRTPS_USE_QOS_FROM_XML is not set)."""
    desc = _load_with_stubs(monkeypatch)
    (actions,) = desc.args
    (arg,) = [a for a in actions if a.args == ("fastdds_profiles",)]
    (parts,) = arg.kwargs["default_value"].args
    share, *rest = parts
    assert share.args == ("vbi_bringup",)
    assert Path(*rest) == Path("config", "fastdds_profiles.xml")
    assert (BRINGUP / Path(*rest)).is_file()
    nodes = [a for a in actions if "executable" in a.kwargs]
    assert len(nodes) == 3
    for node in nodes:
        env = node.kwargs["additional_env"]
        assert env["FASTRTPS_DEFAULT_PROFILES_FILE"].args == ("fastdds_profiles",)
        assert "RMW_FASTRTPS_USE_QOS_FROM_XML" not in env
