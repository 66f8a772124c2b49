"""The configured axle loads' uncertainty in ξ's interval (identification/load_share.py): its
sensitivity against re-identifying with the loads scaled, intervals and a fusion that cover a
load error they were told of, and the parameter."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from vbi_core import AxleRecord, Bridge, RoadSpec, Scenario, simulate_crossing
from vbi_core.errors import ConfigError
from vbi_core.identification import (
    IdentificationOptions,
    ProfileInversion,
    fuse_estimates,
    identify_calibrated,
    identify_damping,
)
from vbi_core.identification.fusion import fuse_curves
from vbi_core.identification.likelihood import WhittleLikelihood
from vbi_core.identification.load_share import load_sensitivity, with_scaled_loads
from vbi_core.identification.options import LikelihoodOptions
from vbi_core.identification.response import BridgeResponse
from vbi_core.identification.uncertainty import LikelihoodCurve
from vbi_core.models.vehicle import HalfCar
from vbi_core.pipeline.config import PipelineConfig

BRIDGE = Bridge.preset("15m", damping_ratio=0.03)


def _loaded(f1: float = 1.0, f2: float = 1.0) -> HalfCar:
    """The half-car configured with its static axle loads scaled (the dynamics unchanged)."""
    return with_scaled_loads(HalfCar(), f1, f2)


def _honest(seed: int = 1, snr: float = 0.0, *, approach: float = 0.0) -> AxleRecord:
    """A crossing of the 15 m bridge at 20 m/s simulated on twice the elements (Newmark)."""
    truth = dataclasses.replace(BRIDGE, n_elements=2 * BRIDGE.n_elements)
    road = RoadSpec(seed=seed)
    sc = Scenario(bridge=truth, speed=20.0, integrator="newmark", snr=snr, noise_seed=seed, road=road)
    if approach:
        sc = dataclasses.replace(sc, approach=50.0, run_out=4.0)
    if approach:
        return AxleRecord.from_crossing(simulate_crossing(sc), approach=approach, run_out=3.5)[0]
    rec, _ = AxleRecord.from_crossing(simulate_crossing(sc))
    return rec


@pytest.mark.parametrize("snr", [0.0, 50.0])
def test_the_sensitivity_is_the_shift_of_the_estimate_with_the_loads_scaled(snr: float) -> None:
    rec = _honest(snr=snr)
    opts = IdentificationOptions()
    inv = ProfileInversion(rec, _loaded(), BRIDGE.span, None, opts)
    lik = WhittleLikelihood(inv, BridgeResponse(inv, BRIDGE, opts))
    g = load_sensitivity(lik, lik.uncertainty().damping)
    h = 0.01
    for i in range(2):
        cars = [_loaded(*((s, 1.0) if i == 0 else (1.0, s))) for s in (1.0 + h, 1.0 - h)]
        up, down = (identify_damping(rec, car, BRIDGE, options=opts).damping_refined for car in cars)
        # a central difference of the whole identification (measured: the same to 4 digits)
        assert g[i] == pytest.approx(math.log(up / down) / math.log((1 + h) / (1 - h)), rel=0.02, abs=0.005)
    assert g.sum() > 0.3  # this bridge and truck: ξ̂ takes up a load error (measured 0.68)
    # a minimum pinned at the grid's edge is no stationary point: no sensitivity (a reviewer's
    # finding: |g| up to 11 there)
    assert np.isnan(load_sensitivity(lik, float(lik.xi_fine[0]))).all()


def test_an_interval_told_of_the_load_uncertainty_covers_a_load_error_of_that_size() -> None:
    rec = _honest(3, approach=45.0)
    heavy = _loaded(1.02, 1.02)  # the configured loads 2 % high
    exact = identify_calibrated(rec, heavy, BRIDGE)
    lo, hi = exact.interval
    assert exact.status == "ok"
    assert not lo <= 0.03 <= hi  # measured: 3.09 % [3.02, 3.16], ok (the loads taken as exact)
    told = identify_calibrated(rec, heavy, BRIDGE, options=_told(0.02))
    lo, hi = told.interval
    assert lo <= 0.03 <= hi  # measured: [2.96, 3.22]
    assert told.damping_refined == pytest.approx(exact.damping_refined, rel=1e-9)  # only the interval
    assert told.likelihood is not None
    assert told.likelihood.load_sd > 0.01  # the share of the loads, carried to the fusion


def test_a_fusion_of_one_vehicle_s_crossings_keeps_the_load_share() -> None:
    heavy = _loaded(1.02, 1.02)
    records = [_honest(seed, approach=45.0) for seed in (3, 4, 5)]
    without = fuse_estimates([identify_calibrated(r, heavy, BRIDGE) for r in records])
    lo, hi = without.interval
    assert not lo <= 0.03 <= hi  # measured: 3.07 % [3.02, 3.12]
    fused = fuse_estimates([identify_calibrated(r, heavy, BRIDGE, options=_told(0.02)) for r in records])
    lo, hi = fused.interval
    # the load error is common to the crossings: it does not average out (measured [2.95, 3.18])
    assert lo <= 0.03 <= hi


def _told(load_uncertainty: float) -> IdentificationOptions:
    return IdentificationOptions(likelihood=LikelihoodOptions(load_uncertainty=load_uncertainty))


def test_the_load_uncertainty_parameter_reaches_the_likelihood_and_is_range_checked(tmp_path: Path) -> None:
    assert PipelineConfig(load_uncertainty=0.02).identification_options().likelihood.load_uncertainty == 0.02
    with pytest.raises(ConfigError, match=r"load_uncertainty.*\[0, 0\.5\]"):
        PipelineConfig(load_uncertainty=0.9)
    with pytest.raises(ConfigError, match=r"load_uncertainty.*\[0, 0\.5\]"):
        LikelihoodOptions(load_uncertainty=-0.1)
    f = tmp_path / "vbi.yaml"
    f.write_text("/**:\n  ros__parameters:\n    load_uncertainty: 0.03\n")
    assert PipelineConfig.from_file(f).identification_options().likelihood.load_uncertainty == 0.03


def _quadratic(sd: float, load_sd: float, xs: np.ndarray) -> LikelihoodCurve:
    """A crossing's curve: standard error ``sd`` in ln ξ about 3 %, its floor carrying ``load_sd``
    (what :meth:`WhittleLikelihood.uncertainty` stores)."""
    total = math.hypot(1e-3, load_sd)
    return LikelihoodCurve(
        xi=xs,
        nll=0.5 * ((np.log(xs) - math.log(0.03)) / sd) ** 2,
        dispersion=1.0,
        kappa=1.0,
        n_band=9,
        floor=1.0 + (total / sd) ** 2,
        model_sd=1e-3,
        load_sd=load_sd,
    )


def test_the_fusion_gives_back_the_information_weighted_load_share_once() -> None:
    """The common load error moves the joint minimum by Σ w_j g_j ε / Σ w_j: ten sharp crossings
    with a 2 % share and one vague crossing whose share is 30 % fuse to about ± 1.645 · 2 %, not to
    the vague one's 30 % (the largest, a reviewer's finding) nor to 2 %/√10."""
    xs = np.geomspace(0.002, 0.1, 4000)
    sharp = [_quadratic(0.01, 0.02, xs) for _ in range(10)]
    fused = fuse_curves([*sharp, _quadratic(0.5, 0.3, xs)])
    half = 0.5 * math.log(fused.interval[1] / fused.interval[0])
    noise = 0.01 / math.sqrt(10)  # the ten crossings' noise alone (the vague one adds ~nothing)
    # measured: the half-width in ln ξ 1.645 · √(0.02² + noise² + σ_m²) within 2 %
    assert half == pytest.approx(1.645 * math.sqrt(0.02**2 + noise**2 + 1e-6), rel=0.03)
    # a crossing whose share could not be computed (NaN) does not spread
    nan = dataclasses.replace(sharp[0], load_sd=math.nan)
    again = fuse_curves([*sharp, nan])
    assert math.isfinite(math.log(again.interval[1] / again.interval[0]))
    assert 0.5 * math.log(again.interval[1] / again.interval[0]) < 0.05
