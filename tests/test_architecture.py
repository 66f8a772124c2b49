"""The structure holds: seams that take a new model without touching the core, one parameter
table, one message definition, layers that import only downwards, files of a readable size."""

from __future__ import annotations

import ast
import dataclasses
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from vbi_core import AxleRecord, IdentificationOptions, Scenario, identify_damping, simulate_crossing
from vbi_core.dynamics import INTEGRATORS, Newmark, register_integrator
from vbi_core.identification import OBJECTIVES, BridgeResponse, ProfileInversion, RError, register_objective
from vbi_core.models.vehicle import HalfCar
from vbi_core.models.vehicle_model import VEHICLE_MODELS, register_vehicle_model
from vbi_core.parameters import PARAMETERS
from vbi_core.pipeline import parameter_specs

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "src" / "vbi_core" / "vbi_core"


@pytest.fixture
def clean_registries() -> Iterator[None]:
    """Registries as they were (a test's toy entries do not leak into other tests)."""
    objectives, models, integrators = dict(OBJECTIVES), dict(VEHICLE_MODELS), dict(INTEGRATORS)
    yield
    OBJECTIVES.clear()
    OBJECTIVES.update(objectives)
    VEHICLE_MODELS.clear()
    VEHICLE_MODELS.update(models)
    INTEGRATORS.clear()
    INTEGRATORS.update(integrators)


class _WeightedRError:
    """A toy objective: the paper's r_error, doubled (same minimum), counting its calls."""

    calls = 0

    def __init__(self, inv: ProfileInversion, response: BridgeResponse) -> None:
        self._inner = RError(inv, response)

    def errors(self, xis: NDArray[np.float64]) -> NDArray[np.float64]:
        type(self).calls += 1
        return 2.0 * self._inner.errors(xis)

    def __call__(self, xi: float) -> float:
        return float(self.errors(np.array([xi]))[0])


def test_a_registered_objective_is_selected_by_name(short_scenario: Scenario, clean_registries: None) -> None:
    register_objective("toy", _WeightedRError)
    record, _ = AxleRecord.from_crossing(simulate_crossing(short_scenario))
    paper = identify_damping(
        record,
        short_scenario.vehicle,
        short_scenario.bridge,
        options=IdentificationOptions(objective="r_error"),
    )
    toy = identify_damping(
        record, short_scenario.vehicle, short_scenario.bridge, options=IdentificationOptions(objective="toy")
    )
    assert _WeightedRError.calls > 0
    np.testing.assert_allclose(toy.error, 2.0 * paper.error, rtol=1e-12)
    assert toy.damping == paper.damping
    with pytest.raises(ValueError, match=r"objective must be one of 'r_error', .*'toy' \(got 'nope'\)"):
        IdentificationOptions(objective="nope")


@dataclasses.dataclass(frozen=True)
class _Van(HalfCar):
    """A toy vehicle model: the half-car's equations with other numbers and presets."""


def test_a_registered_vehicle_model_is_built_from_the_config_and_simulated(
    short_scenario: Scenario, clean_registries: None
) -> None:
    register_vehicle_model(
        "van",
        _Van,
        presets={"small": lambda: _Van(body_mass=3000.0, pitch_inertia=4000.0, k1=4e5, k2=5e5)},
        default_preset="small",
    )
    sc = Scenario.from_dict(
        {"bridge.preset": "15m", "approach": 10.0, "vehicle.model": "van", "vehicle.c1": 4e3}
    )
    assert isinstance(sc.vehicle, _Van)
    assert (sc.vehicle.body_mass, sc.vehicle.c1) == (3000.0, 4e3)
    assert sc.to_dict()["vehicle"]["model"] == "van"
    cr = simulate_crossing(sc)
    # the toy's contact forces balance its body's inertia, m ÿ = Σ (R_i − P_i) (eqs. 1, 5, 8)
    veh = sc.vehicle
    body_acc = np.linalg.solve(veh.contact_matrix, cr.acceleration.T).T
    dyn = (cr.contact_force - np.array(veh.static_axle_loads(sc.gravity))).sum(axis=1)
    np.testing.assert_allclose(veh.body_mass * body_acc[:, 0], dyn, rtol=0, atol=1e-3 * np.abs(dyn).max())
    record, _ = AxleRecord.from_crossing(cr, pre_roll=0.45)  # 10 C/K of the van's rear axle: 0.4 s
    est = identify_damping(record, sc.vehicle, sc.bridge)
    assert est.damping_refined == pytest.approx(sc.bridge.damping_ratio, rel=0.02)
    with pytest.raises(
        ValueError, match=r"vehicle\.model must be one of 'half_car', 'half_car_axles', 'van' \(got 'bus'\)"
    ):
        Scenario.from_dict({"vehicle.model": "bus"})


def test_a_registered_integrator_is_selected_by_the_scenario(
    short_scenario: Scenario, clean_registries: None
) -> None:
    # Newmark with numerical damping (γ = 0.55, β = (γ + ½)²/4, unconditionally stable) as a new
    # integrator: the same crossing as the average-acceleration rule to the integrators' difference
    register_integrator("newmark_damped", lambda dt, **_: Newmark(dt, beta=0.275625, gamma=0.55))
    a = simulate_crossing(short_scenario.replace(integrator="newmark_damped")).acceleration
    b = simulate_crossing(short_scenario.replace(integrator="newmark")).acceleration
    assert not np.array_equal(a, b)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-3 * np.abs(b).max())


def test_every_configuration_key_is_in_the_one_parameter_table() -> None:
    assert {s.name for s in parameter_specs()} == set(PARAMETERS)
    for spec in parameter_specs():
        p = PARAMETERS[spec.name]
        assert (spec.description, spec.unit, spec.minimum, spec.maximum) == (
            p.description,
            p.unit,
            p.minimum,
            p.maximum,
        )
        assert p.check(spec.default) == spec.default, spec.name  # every default is allowed by its range


def test_numbers_given_as_strings_are_rejected_by_name() -> None:
    with pytest.raises(ValueError, match=r"bridge\.damping_ratio must be a number \(got '0\.03'\)"):
        Scenario.from_dict({"bridge.damping_ratio": "0.03"})


def test_the_core_message_definitions_are_the_interface_package_s() -> None:
    iface = ROOT / "src" / "vbi_interfaces" / "msg"
    names = sorted(p.name for p in iface.glob("*.msg"))
    assert names == sorted(p.name for p in (CORE / "data").glob("*.msg"))
    assert "BridgeEstimate.msg" in names
    for name in names:
        assert (CORE / "data" / name).read_text() == (iface / name).read_text(), name
        assert f'"msg/{name}"' in (iface.parent / "CMakeLists.txt").read_text(), name


#: Subpackages of vbi_core by layer: a module may import its own layer and those below.
LAYERS = {
    "errors": 0, "_validate": 0, "_blas": 0, "parameters": 0,
    "models": 1, "dynamics": 1,
    "config": 2,
    "simulation": 3,
    "identification": 4,
    "io": 5,
    "pipeline": 6,
    "studies": 7, "cli": 7, "monitoring": 7,
    "__init__": 8,
}  # fmt: skip


def _core_imports() -> Iterator[tuple[str, str]]:
    for path in CORE.rglob("*.py"):
        rel = path.relative_to(CORE)
        own = rel.parts[0].removesuffix(".py")
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                if node.level == 0:
                    mod = node.module or ""
                    if mod.startswith("vbi_core."):
                        yield own, mod.split(".")[1]
                    elif mod.split(".")[0] in {"rclpy", "rosidl_runtime_py", "vbi_sim_node", "vbi_ros"}:
                        yield own, "ROS:" + mod
                    continue
                depth = len(rel.parts) - 1  # package depth of the importing module
                if node.level > depth and node.module:
                    yield own, node.module.split(".")[0]
                elif node.level == depth + 1 and node.module is None:
                    yield own, node.names[0].name
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name.split(".")[0] in {"rclpy", "vbi_sim_node", "vbi_ros"}:
                        yield own, "ROS:" + alias.name


def test_core_layers_import_only_downwards_and_never_ros() -> None:
    bad = []
    for own, other in _core_imports():
        if other.startswith("ROS:"):
            bad.append(f"{own} imports {other[4:]}")
        elif other in LAYERS and LAYERS[other] > LAYERS[own]:
            bad.append(f"{own} (layer {LAYERS[own]}) imports {other} (layer {LAYERS[other]})")
    assert not bad, bad


def _module_graph(package: Path) -> dict[str, set[str]]:
    """Each module of ``package`` → the modules of it that it imports (relative imports, those
    under ``TYPE_CHECKING`` included)."""
    graph: dict[str, set[str]] = {}
    for path in package.glob("*.py"):
        name = path.stem
        graph[name] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                if node.module:
                    graph[name].add(node.module.split(".")[0])
                else:
                    graph[name].update(a.name for a in node.names)
    return graph


@pytest.mark.parametrize(
    "package", ["identification", "identification/calibration", "models", "io", "pipeline", "simulation"]
)
def test_a_subpackage_s_modules_import_no_circle(package: str) -> None:
    graph = _module_graph(CORE / package)
    graph.pop("__init__", None)
    state: dict[str, int] = {}
    cycles: list[list[str]] = []

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph.get(node, ())):
            if nxt not in graph:
                continue
            if state.get(nxt) == 1:
                cycles.append([*path[path.index(nxt) :], nxt])
            elif nxt not in state:
                visit(nxt, [*path, nxt])
        state[node] = 2

    for start in sorted(graph):
        if start not in state:
            visit(start, [start])
    assert not cycles, [" -> ".join(c) for c in cycles]


def test_the_nodes_import_no_scipy_submodule_before_they_listen() -> None:
    """The core takes scipy's submodules on first use (``import scipy``; ``scipy.signal.…``
    loads them lazily): ``scipy.signal`` and ``scipy.stats`` alone took 0.5 s of a restarted
    identifier's 1.1 s of imports, before it could listen."""
    import subprocess
    import sys

    code = (
        "import sys, vbi_identify_node.node, vbi_tools.recorder, vbi_sim_node.node; "
        "print(sorted(m for m in sys.modules if m.split('.')[:2] in "
        "[['scipy', s] for s in ('signal', 'stats', 'optimize', 'interpolate', 'linalg', 'sparse')]))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.strip() == "[]", out.stdout[:500]


def test_no_source_file_is_over_400_lines() -> None:
    long = {
        str(p.relative_to(ROOT)): n
        for p in (ROOT / "src").rglob("*.py")
        if (n := len(p.read_text().splitlines())) > 400
    }
    assert not long, long


def test_docs_and_docstrings_point_to_no_file_outside_the_repository() -> None:
    """Docstrings once sent readers to ``/tmp/h11/REPORT.md``, in no repository (issue 22): what
    they refer to must be in ``docs/``."""
    files = [
        *(ROOT / "src").rglob("*.py"),
        *(ROOT / "benchmarks").rglob("*.py"),
        *(ROOT / "docs").rglob("*.md"),
        ROOT / "README.md",
        ROOT / "ARCHITECTURE.md",
    ]
    pointers = [
        f"{f.relative_to(ROOT)}:{n}: {line.strip()}"
        for f in files
        for n, line in enumerate(f.read_text().splitlines(), 1)
        if "/tmp/" in line
    ]
    assert not pointers, pointers


def test_the_parameter_docs_are_generated_from_the_table() -> None:
    from vbi_core.parameters import markdown_table

    assert (ROOT / "docs" / "parameters.md").read_text().endswith(markdown_table())


def test_a_registered_study_kind_runs_end_to_end(tmp_path: Path) -> None:
    from vbi_core.studies.campaign import run_study
    from vbi_core.studies.definitions import Study
    from vbi_core.studies.kinds import STUDY_KINDS, StudyKind, register_study_kind

    def first_only(study: Study) -> list[Any]:
        return list(study.cases()[:1])

    def plot_text(study: Study, results: Any, path: Path, title: str) -> None:
        path.write_text(f"{title}: {len(results)} run(s)\n")

    saved = dict(STUDY_KINDS)
    try:
        register_study_kind(StudyKind("first_only", first_only, plot_text))
        study = Study(name="toy", kind="first_only", spans=("15m",), speeds=(30.0, 20.0), dampings=(0.03,))
        summary = run_study(study, tmp_path, backend="serial", progress=False)
    finally:
        STUDY_KINDS.clear()
        STUDY_KINDS.update(saved)
    assert summary["runs"] == 1
    assert (tmp_path / "toy" / "toy.png").read_text() == "toy: 1 run(s)\n"
    rows = (tmp_path / "toy" / "results.csv").read_text().splitlines()
    assert len(rows) == 2  # header and the one run
    assert summary["spans"]["15m"]["mean"] < 0.5  # error of ξ [% of the truth], noise-free
