"""The noise-aware estimator (issue 12): noise from the data, intervals and their coverage, the
estimator against the paper's r_error, fusion, the ok rule, the JSON of ``vbi identify``."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.stats

from vbi_core import (
    AxleRecord,
    Bridge,
    ConfigError,
    IdentificationOptions,
    RoadSpec,
    Scenario,
    identify_damping,
    simulate_crossing,
)
from vbi_core.cli import main as vbi
from vbi_core.identification import DampingEstimate, Fusion, fuse_estimates
from vbi_core.identification.fusion import OUTLIER_LEVEL, FusionOptions, fuse_curves, outlier_threshold
from vbi_core.identification.noise import estimate_noise_sigma, residual_psd
from vbi_core.identification.uncertainty import LikelihoodCurve, level_interval, lr_quantile
from vbi_core.models.vehicle import HalfCar
from vbi_core.pipeline.config import PipelineConfig
from vbi_core.simulation.crossing import Crossing

XI = 0.03
N_DRAWS = 24


@pytest.fixture(scope="module")
def crossing() -> Crossing:
    sc = Scenario(
        bridge=Bridge.preset("25m"), road=RoadSpec(road_class="A", seed=5), speed=30.0, approach=10.0
    )
    return simulate_crossing(sc)


def _noisy(crossing: Crossing, snr: float, seed: int) -> tuple[AxleRecord, np.ndarray]:
    rec, x0 = AxleRecord.from_crossing(crossing, measured=False)
    on = crossing.acceleration[crossing.window]
    sigma = np.std(on, axis=0) / snr
    acc = rec.acceleration + np.random.default_rng(seed).standard_normal(rec.acceleration.shape) * sigma
    return dataclasses.replace(rec, acceleration=acc), x0


@pytest.fixture(scope="module")
def draws(crossing: Crossing) -> list[tuple[DampingEstimate, DampingEstimate, np.ndarray]]:
    """N_DRAWS noise draws at SNR 20 of one 25 m crossing, each by the likelihood and r_error."""
    sc = crossing.scenario
    out = []
    for seed in range(N_DRAWS):
        rec, x0 = _noisy(crossing, 20.0, 100 + seed)
        opts = IdentificationOptions(lowpass=100.0)
        est = identify_damping(rec, sc.vehicle, sc.bridge, initial_state=x0, options=opts)
        ref = identify_damping(
            rec,
            sc.vehicle,
            sc.bridge,
            initial_state=x0,
            options=dataclasses.replace(opts, objective="r_error"),
        )
        out.append((est, ref, np.std(crossing.acceleration[crossing.window], axis=0) / 20.0))
    return out


def test_the_noise_level_is_measured_from_the_spectrum_above_the_signal() -> None:
    rng = np.random.default_rng(0)
    t = np.arange(40000) / 8192.0
    signal = np.stack([np.sin(2 * np.pi * 3 * t), 0.5 * np.sin(2 * np.pi * 40 * t)], axis=1)
    sigma = np.array([0.02, 0.07])
    est = estimate_noise_sigma(signal + rng.standard_normal(signal.shape) * sigma, 8192.0)
    np.testing.assert_allclose(est, sigma, rtol=0.04)
    # a slower sampling rate moves the band below Nyquist
    assert np.all(np.isfinite(estimate_noise_sigma(rng.standard_normal((4000, 2)), 1000.0)))


def test_the_closed_form_noise_spectrum_is_positive_and_none_for_other_models() -> None:
    f = np.linspace(0.5, 30.0, 50)
    psd = residual_psd(HalfCar(), 20.0, 8192.0, f, [0.05, 0.05])
    assert psd is not None
    assert np.all(psd > 0)
    assert residual_psd(object(), 20.0, 8192.0, f, [0.05, 0.05]) is None  # type: ignore[arg-type]


def test_noise_free_data_stay_exact_and_ok(crossing: Crossing) -> None:
    rec, x0 = AxleRecord.from_crossing(crossing, measured=False)
    sc = crossing.scenario
    est = identify_damping(rec, sc.vehicle, sc.bridge, initial_state=x0)
    assert est.damping_refined == pytest.approx(XI, rel=1e-3)
    lo, hi = est.interval
    assert lo <= est.damping_refined <= hi
    assert est.status == "ok"
    assert est.noise[0] < 1e-3  # σ̂ ≈ 0 (numerical noise only): the spectrum's scale is immaterial


def test_the_noise_is_estimated_and_reported(
    draws: list[tuple[DampingEstimate, DampingEstimate, np.ndarray]],
) -> None:
    for est, _, sigma in draws[:5]:
        np.testing.assert_allclose(est.noise, sigma, rtol=0.06)
        assert est.std > 0
        assert est.interval[0] < est.damping_refined < est.interval[1]


def test_the_90_percent_interval_covers_the_truth_within_binomial_tolerance(
    draws: list[tuple[DampingEstimate, DampingEstimate, np.ndarray]],
) -> None:
    covered = sum(e.interval[0] <= XI <= e.interval[1] for e, _, _ in draws)
    # a 99.9 % two-sided binomial band around 90 % for N_DRAWS draws
    lo = scipy.stats.binom.ppf(0.0005, N_DRAWS, 0.9)
    assert lo <= covered <= N_DRAWS, covered


def test_the_likelihood_beats_the_paper_s_r_error_on_noisy_crossings(
    draws: list[tuple[DampingEstimate, DampingEstimate, np.ndarray]],
) -> None:
    mae = np.mean([abs(e.damping_refined / XI - 1) for e, _, _ in draws])
    mae_ref = np.mean([abs(r.damping_refined / XI - 1) for _, r, _ in draws])
    assert mae < 0.7 * mae_ref, (mae, mae_ref)


def test_fusion_shrinks_the_error_and_the_interval(
    draws: list[tuple[DampingEstimate, DampingEstimate, np.ndarray]],
) -> None:
    singles = [e for e, _, _ in draws]
    fused = [fuse_estimates(singles[i : i + 8]) for i in range(0, N_DRAWS, 8)]
    single_err = np.mean([abs(e.damping_refined / XI - 1) for e in singles])
    fused_err = np.mean([abs(f.damping / XI - 1) for f in fused])
    assert fused_err < single_err
    single_w = np.median([e.interval[1] - e.interval[0] for e in singles])
    fused_w = np.median([f.interval[1] - f.interval[0] for f in fused])
    assert fused_w < 0.6 * single_w  # about 1/√8 = 0.35
    assert all(f.method == "likelihood" and f.n_used + f.n_outliers == 8 for f in fused)


def test_the_running_fusion_adds_resets_and_counts_rejected_crossings(
    draws: list[tuple[DampingEstimate, DampingEstimate, np.ndarray]],
) -> None:
    fusion = Fusion()
    assert math.isnan(fusion.current().damping)
    assert fusion.current().n_used == 0
    for e, _, _ in draws[:3]:
        now = fusion.add(e)
    assert now.n_used == 3
    assert now.interval[0] < now.damping < now.interval[1]
    assert fusion.add(DampingEstimate.rejected("dropped samples")).n_rejected == 1
    assert fusion.current() is fusion.current()
    fusion.reset()
    assert len(fusion) == 0
    assert fusion.current().n_used == 0


def test_an_outlier_is_left_out_and_counted(
    draws: list[tuple[DampingEstimate, DampingEstimate, np.ndarray]],
) -> None:
    good = [e for e, _, _ in draws[:6]]
    lk = good[0].likelihood
    assert lk is not None
    assert lk.kappa_dof == IdentificationOptions().likelihood.n_bootstrap  # κ's draws, for F(1, ν)
    # a crossing whose likelihood says 5 %, sharply (a model mismatch)
    bad_curve = dataclasses.replace(lk, nll=200.0 * np.log(lk.xi / 0.05) ** 2, dispersion=1.0, kappa=1.0)
    bad = dataclasses.replace(good[0], damping_refined=0.05, likelihood=bad_curve)
    fused = fuse_estimates([*good, bad])
    # the mismatched crossing is left out (a genuine one may be too, at the family-wise 1 %) and counted
    assert fused.n_outliers >= 1
    assert fused.n_rejected == fused.n_outliers
    assert fused.n_used + fused.n_outliers == 7
    assert 0.05 not in fused.estimates
    # the joint estimate is that of the genuine crossings alone, and its interval holds the truth
    if fused.n_outliers == 1:
        assert fused.damping == pytest.approx(fuse_estimates(good).damping, rel=1e-9)
    assert fused.interval[0] <= XI <= fused.interval[1]


@pytest.mark.parametrize("kappa_dof", [math.inf, 16.0])
def test_crossings_that_agree_with_the_noise_model_are_left_out_at_the_family_wise_level(
    kappa_dof: float,
) -> None:
    """Exact Gaussian likelihoods of 20 crossings (standard errors 5-20 % in ln ξ, minima drawn
    about the truth; with ``kappa_dof`` 16 each curve's sandwich factor an estimate κ̂ ~ χ²₁₆/16,
    as from 16 draws): the fusion leaves a crossing out in at most ~1 % of 400 fusions
    (Bonferroni: each tested at 1 %/20 of its law, χ²₁ or F(1, 16)), where testing each at 1 %
    (family-wise 20 %) does so in ~15 %."""
    rng = np.random.default_rng(5)
    xs = np.geomspace(0.002, 0.1, 2000)
    n, trials = 20, 400
    left_out = {0.01: 0, 0.2: 0}
    for _ in range(trials):
        sd = rng.uniform(0.05, 0.2, n)
        centre = np.log(XI) + sd * rng.standard_normal(n)
        kappa = rng.chisquare(16, n) / 16 if math.isfinite(kappa_dof) else np.ones(n)
        curves = [
            LikelihoodCurve(
                xi=xs,
                nll=0.5 * ((np.log(xs) - m) / s) ** 2,
                dispersion=1.0,
                kappa=kap,
                n_band=9,
                kappa_dof=kappa_dof,
            )
            for m, s, kap in zip(centre, sd, kappa, strict=True)
        ]
        for level in left_out:
            fused = fuse_curves(curves, options=FusionOptions(outlier_level=level))
            left_out[level] += bool(fused.outliers)
    band = 3.0 * math.sqrt(0.01 * 0.99 / trials)  # 3 binomial sd of a 1 % rate: ±1.5 %
    assert left_out[0.01] / trials <= 0.01 + band
    assert left_out[0.2] / trials > 0.05
    with pytest.raises(ConfigError, match="outlier_level"):
        FusionOptions(outlier_level=1.0)


def test_the_interval_quantile_is_a_squared_student_t_when_kappa_is_estimated() -> None:
    """F(1, ν) is t_ν² (closed form): 3.048 for the 16 bootstrap draws, χ²₁'s 2.706 when known."""
    assert lr_quantile(16.0) == pytest.approx(scipy.stats.t.ppf(0.95, 16) ** 2, rel=1e-9)
    assert lr_quantile(math.inf) == pytest.approx(scipy.stats.norm.ppf(0.95) ** 2, rel=1e-9)
    assert lr_quantile(1e6) == pytest.approx(lr_quantile(math.inf), rel=1e-4)


def test_the_interval_holds_its_minimum_when_the_threshold_is_below_the_sampled_minimum() -> None:
    xs = np.linspace(0.029, 0.031, 21)
    vals = (xs - 0.03004) ** 2  # the sampled minimum at 0.0300 lies 1.6e-9 above the true one
    k = int(np.argmin(vals))
    lower, upper, closed = level_interval(xs, vals, k, 0.0, 1e-13)  # noise-free: threshold ~0
    assert lower <= xs[k] <= upper
    assert closed
    lower, upper, _ = level_interval(xs, vals, k, 0.0, 0.25e-6)  # the ends at ±0.5e-3 (linear)
    np.testing.assert_allclose([lower, upper], [0.03004 - 0.5e-3, 0.03004 + 0.5e-3], rtol=0, atol=5e-6)


def test_ok_needs_a_narrow_interval_and_says_why_not(crossing: Crossing) -> None:
    rec, x0 = _noisy(crossing, 20.0, 7)
    sc = crossing.scenario
    strict = IdentificationOptions(lowpass=100.0, ok_width=1e-3)
    est = identify_damping(rec, sc.vehicle, sc.bridge, initial_state=x0, options=strict)
    assert est.status == "low_confidence"
    assert "ok_width 0.001" in est.reason
    with pytest.raises(ValueError, match="ok_width"):
        IdentificationOptions(ok_width=0.0)
    assert PipelineConfig(ok_width=0.1).identification_options().ok_width == 0.1


def test_the_bootstrap_is_seeded(crossing: Crossing) -> None:
    rec, x0 = _noisy(crossing, 20.0, 3)
    sc = crossing.scenario
    a, b = (identify_damping(rec, sc.vehicle, sc.bridge, initial_state=x0) for _ in range(2))
    assert a.damping_refined == b.damping_refined
    assert a.interval == b.interval


def test_the_bootstrap_on_thebridge_window_has_the_whole_record_s_noise_spectrum(
    crossing: Crossing, monkeypatch: pytest.MonkeyPatch
) -> None:
    """At constant speed the noise records may start just before the bridge (module
    ``likelihood.bridge_window``): the same spectrum within Monte-Carlo error as noise records
    spanning the whole approach, from independent draws."""
    from vbi_core.identification import likelihood
    from vbi_core.identification.inversion import ProfileInversion
    from vbi_core.identification.response import BridgeResponse

    rec, x0 = _noisy(crossing, 20.0, 4)
    sc = crossing.scenario
    psd = {}
    for whole, seed in ((False, 1), (True, 2)):
        base = IdentificationOptions(lowpass=100.0)
        lk = dataclasses.replace(base.likelihood, n_bootstrap=128, seed=seed)
        opts = dataclasses.replace(base, likelihood=lk)
        inv = ProfileInversion(rec, sc.vehicle, sc.bridge.span, x0, opts)
        window, offset = likelihood.bridge_window(inv)
        assert window.n_samples < rec.n_samples
        assert offset > 0
        if whole:
            monkeypatch.setattr(likelihood, "bridge_window", lambda inv: (inv.record, 0))
        psd[whole] = likelihood.WhittleLikelihood(inv, BridgeResponse(inv, sc.bridge, opts)).psd
    ratio = psd[False] / psd[True]
    # per bin: two means of 128 |X|² (χ²₂ draws), each ±9 %; over the band's bins ±2-3 %
    assert np.median(ratio) == pytest.approx(1.0, abs=0.08)
    assert np.mean(ratio) == pytest.approx(1.0, abs=0.08)
    assert np.all((ratio > 0.6) & (ratio < 1.6))


@pytest.mark.parametrize("lowpass", [0.0, 100.0])
def test_stacked_noise_records_give_each_record_s_profile_mismatch(
    crossing: Crossing, lowpass: float
) -> None:
    """The bootstrap propagates its draws together (leading axis): steps 1-5 of each draw as of
    that draw alone, its own record through :class:`ProfileInversion` and ``RError.for_record``."""
    from vbi_core.identification.inversion import ProfileInversion
    from vbi_core.identification.objectives import RError
    from vbi_core.identification.response import BridgeResponse

    rec, x0 = _noisy(crossing, 20.0, 7)
    sc = crossing.scenario
    opts = IdentificationOptions(lowpass=lowpass)
    inv = ProfileInversion(rec, sc.vehicle, sc.bridge.span, x0, opts)
    response = BridgeResponse(inv, sc.bridge, opts)
    objective = RError(inv, response)
    rest = np.zeros(4)
    noise = np.random.default_rng(3).standard_normal((3, *rec.acceleration.shape)) * 0.05
    geometry = ProfileInversion(
        dataclasses.replace(rec, acceleration=np.zeros_like(noise[0])), sc.vehicle, sc.bridge.span, rest, opts
    )
    motion = geometry.motion(noise)
    dv = geometry.profile_difference(geometry.linear_correction(motion.wheel_displacement))
    stacked = objective.for_records(dv, response.with_forces(-motion.tyre_force))
    xis = np.array([0.01, 0.03])
    together = stacked.differences(xis)
    assert together.shape == (3, 2, objective.front.size)
    loads = np.array(sc.vehicle.static_axle_loads(opts.gravity))
    for j in range(3):
        one = ProfileInversion(
            dataclasses.replace(rec, acceleration=noise[j]), sc.vehicle, sc.bridge.span, rest, opts
        )
        alone = objective.for_record(one, response.with_forces(one.contact_force - loads)).differences(xis)
        np.testing.assert_allclose(together[j], alone, rtol=0, atol=1e-9 * np.abs(alone).max())


def test_vbi_identify_json_has_the_interval_and_the_combined_estimate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sc = Scenario(bridge=Bridge.preset("15m"), road=RoadSpec(road_class="A", seed=3), approach=10.0, snr=20.0)
    path = simulate_crossing(sc).save(tmp_path / "c.npz")
    assert vbi(["identify", str(path), "--known-ic", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    est = doc["estimate"]
    assert len(est["interval"]) == 2
    assert est["std"] > 0
    assert len(est["noise"]) == 2
    assert est["interval"][0] < est["damping_refined"] < est["interval"][1]
    comb = doc["combined"]
    assert set(comb) >= {"damping", "interval", "n_used", "n_rejected"}
    assert comb["n_used"] == 1
    json.loads(json.dumps(comb), parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))


# -- noise-free crossings, the model-form floor and what enters the fusion (issue 22) ---------------
#: A bridge of no preset (21 m, its own EJ and mass), ξ 2.7 %, crossed at six speeds, noise-free.
OWN_BRIDGE = Bridge(span=21.0, second_moment=0.9, mass_per_length=9000.0, damping_ratio=0.027, n_elements=20)
OWN_SPEEDS = (14.0, 17.0, 20.0, 23.0, 26.0, 29.0)


@pytest.fixture(scope="module")
def noise_free_crossings() -> list[DampingEstimate]:
    """Six noise-free crossings of :data:`OWN_BRIDGE` by the default chain (calibrated, the record
    the pipeline keeps: 45 m before, 3.5 m after)."""
    from vbi_core.identification import identify_calibrated

    out = []
    for v in OWN_SPEEDS:
        sc = Scenario(
            bridge=OWN_BRIDGE, road=RoadSpec(road_class="A", seed=3), speed=v, approach=50.0, run_out=5.0
        )
        rec, _ = AxleRecord.from_crossing(simulate_crossing(sc), approach=45.0, run_out=3.5)
        out.append(identify_calibrated(rec, sc.vehicle, OWN_BRIDGE))
    return out


def test_noise_free_crossings_fuse_without_outliers_and_near_the_truth(
    noise_free_crossings: list[DampingEstimate],
) -> None:
    """Issue 22: six distinct noise-free crossings (within 0.2 % of the truth) left 3 out as
    outliers, two copies of one crossing one: each curve's statistic was read at the joint
    minimum's grid sample instead of at the minimum, and without the model-form floor their
    ±0.004 % intervals made ±0.01 % differences significant."""
    xi = OWN_BRIDGE.damping_ratio
    assert all(e.status == "ok" for e in noise_free_crossings)
    assert all(abs(e.damping_refined / xi - 1) < 3e-3 for e in noise_free_crossings)  # the premise
    fused = fuse_estimates(noise_free_crossings)
    assert fused.n_outliers == 0
    assert fused.n_used == 6
    assert fused.ok
    assert abs(fused.damping / xi - 1) < 1e-3
    assert fused.interval[0] <= xi <= fused.interval[1]
    twice = fuse_estimates([noise_free_crossings[0], noise_free_crossings[0]])
    assert twice.n_outliers == 0
    assert twice.damping == pytest.approx(noise_free_crossings[0].damping_refined, rel=1e-5)


def test_the_stored_curve_is_zero_at_the_crossing_s_minimum(
    noise_free_crossings: list[DampingEstimate],
) -> None:
    """The curve is ``ℓ − ℓ_min`` with the true minimum (between its samples): a cubic spline
    through the samples around the estimate is ~0 there and nowhere below 0."""
    import scipy.interpolate

    for e in noise_free_crossings:
        lk = e.likelihood
        assert lk is not None
        k = int(np.argmin(lk.nll))
        u = np.log(lk.xi[k - 3 : k + 4])
        spline = scipy.interpolate.CubicSpline(u, lk.nll[k - 3 : k + 4])
        at_min = float(spline(np.log(e.damping_refined)))
        assert np.min(lk.nll) >= 0.0
        assert abs(at_min) <= 1e-3 * float(np.min(lk.nll[[k - 1, k + 1]])) + 1e-9


def test_an_interval_carries_the_model_form_floor_alone_and_fused(
    noise_free_crossings: list[DampingEstimate],
) -> None:
    """Issue 22, item 5: a noise-free interval is at least ± z₀.₉₅ σ_m (σ_m = MODEL_TOLERANCE of
    ξ, in quadrature with the noise's ~1e-5) and holds the truth; the fused one does not shrink
    below it either (the model error is common to the crossings, not divided by √N)."""
    from vbi_core.identification.uncertainty import MODEL_TOLERANCE, Z_95

    xi = OWN_BRIDGE.damping_ratio
    floor = Z_95 * MODEL_TOLERANCE
    for e in noise_free_crossings:
        lo, hi = e.interval
        assert lo <= xi <= hi
        assert np.log(hi / lo) / 2 >= 0.95 * floor
        assert e.likelihood is not None
        assert e.likelihood.model_sd == MODEL_TOLERANCE
    lo, hi = fuse_estimates(noise_free_crossings).interval
    assert np.log(hi / lo) / 2 == pytest.approx(floor, rel=0.1)


def test_the_model_form_floor_leaves_a_noisy_interval_nearly_unchanged(
    draws: list[tuple[DampingEstimate, DampingEstimate, np.ndarray]],
) -> None:
    """At SNR 20 the noise's standard error is several % of ξ: adding 0.1 % in quadrature moves
    the interval's width by well under 1 %."""
    for e, _, _ in draws[:4]:
        lk = e.likelihood
        assert lk is not None
        assert 1.0 <= lk.floor < 1.01


def _mismatched(good: DampingEstimate, xi: float) -> DampingEstimate:
    """A model_mismatch crossing whose (wide) curve says ``xi``: the outlier test keeps it."""
    lk = good.likelihood
    assert lk is not None
    sd = 0.3  # in ln ξ: as wide as a low-confidence crossing's
    curve = dataclasses.replace(lk, nll=0.5 * (np.log(lk.xi / xi) / sd) ** 2, dispersion=1.0, kappa=1.0)
    return dataclasses.replace(good, status="model_mismatch", damping_refined=xi, likelihood=curve)


def test_a_model_mismatch_crossing_is_not_fused_live_or_offline(
    draws: list[tuple[DampingEstimate, DampingEstimate, np.ndarray]],
) -> None:
    """Issue 22, item 9: the crossings fused are the ``ok`` and ``low_confidence`` ones; a
    ``model_mismatch`` one (the models do not explain it, so its curve's width does not hold
    its error) is left out and counted, in ``fuse_estimates`` (the CLI's ``combined``) and in the
    live ``Fusion`` alike, even when the outlier test would keep it."""
    from vbi_core.identification import combine_estimates

    good = [e for e, _, _ in draws[:5]]
    bad = _mismatched(good[0], 0.045)
    # the premise: as an ordinary crossing the outlier test keeps it and it pulls the estimate
    kept = fuse_estimates([*good, dataclasses.replace(bad, status="low_confidence")])
    assert kept.n_used == 6
    assert kept.n_outliers == 0
    alone = fuse_estimates(good)
    assert kept.damping != pytest.approx(alone.damping, rel=1e-3)
    offline = fuse_estimates([*good, bad])
    fusion = Fusion()
    for e in [*good, bad]:
        live = fusion.add(e)
    for f in (offline, live):
        assert f.n_used == 5
        assert f.n_mismatch == 1
        assert f.n_rejected == 1
        assert f.n_outliers == 0
        assert f.damping == pytest.approx(alone.damping, rel=1e-12)
        assert f.interval == pytest.approx(alone.interval, rel=1e-12)
        assert 0.045 not in f.estimates
    assert offline.to_dict()["n_model_mismatch"] == 1
    # only model_mismatch crossings: nothing to fuse, not ok
    none = fuse_estimates([bad, bad])
    assert math.isnan(none.damping)
    assert not none.ok
    assert none.n_rejected == 2
    assert none.n_mismatch == 2
    # the median fallback (no curves) leaves them out and counts them the same way
    med = combine_estimates([dataclasses.replace(e, likelihood=None) for e in [*good, bad]])
    assert med.n_mismatch == 1
    assert med.n_rejected == 1


def test_copies_of_a_sharp_curve_are_not_outliers_of_each_other() -> None:
    """A sharp curve (no model-form floor) whose minimum lies between its samples: the samples
    next to it are far above the minimum. Each copy's statistic is read at the joint minimum
    (where it is 0), not at the nearest sample (where it exceeded the outlier threshold)."""
    xs = np.geomspace(0.002, 0.1, 2000)
    u0 = 0.5 * (np.log(xs[1000]) + np.log(xs[1001]))  # halfway between two samples
    sd = 1e-4  # in ln ξ: 20× finer than the grid (~2e-3)
    curve = LikelihoodCurve(
        xi=xs, nll=0.5 * ((np.log(xs) - u0) / sd) ** 2, dispersion=1.0, kappa=1.0, n_band=9
    )
    # the premise: the samples next to the minimum are "significant" on their own
    assert 2 * np.min(curve.nll) > 3 * outlier_threshold(OUTLIER_LEVEL, 2)
    for n in (2, 5):
        fused = fuse_curves([curve] * n)
        assert fused.outliers == ()
        assert math.log(fused.damping) == pytest.approx(u0, abs=1e-6)
