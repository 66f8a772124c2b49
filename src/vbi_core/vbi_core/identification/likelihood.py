"""Steps 5-6 as a whitened (Whittle / GLS) likelihood: the objective ``"whittle"``.

The paper's ``r_error = Σ d²`` (``d = r_est,1 − r_est,2``) weights the frequencies of the
mismatch by the accelerometer noise's double integration: it is dominated by a random walk,
while the damping shows in a narrow band around the first bridge frequency. This objective
whitens the mismatch instead. With ``X(ξ) = FFT(w · D² d(ξ))`` (``D²``: second difference, ``w``:
Tukey taper) on the bins ``0 < f_k ≤ 30 Hz``,

    ``ℓ(ξ) = Σ_k |X_k(ξ)|² / (Σ w² · Ŝ_k)``

is the Whittle negative log-likelihood (Whittle 1953; Brillinger 1981, §5.2) of ``D² d`` with
noise spectrum ``Ŝ``: a parametric bootstrap (``n_bootstrap`` white-noise records with the
measured σ̂ pushed through steps 1-5 at a pilot ξ; seeded), floored by the closed form of
:func:`~.noise.residual_psd`. The same noise draws give the sandwich factor ``κ`` of the
interval (bins are correlated by the taper). ``d(ξ)`` is computed on ``options.likelihood.grid``
(40 log-spaced ξ) and its spectrum interpolated by a cubic spline in ``ln ξ``; ℓ is minimised
on ``n_fine`` points with a parabolic refinement.

On noise-free data σ̂ is tiny but the minimum does not depend on the scale of ``Ŝ``; the
interval then comes from the over-dispersion ``c = ℓ_min/n_band`` (the model misfit), widened to
carry the model-form floor (:data:`~.uncertainty.MODEL_TOLERANCE` of ξ in quadrature, and the
configured loads' uncertainty: :mod:`.uncertainty`, :mod:`.load_share`, ``docs/intervals.md``).

Measured (``benchmarks/validate_uncertainty.py``, honest data, session 18): mean absolute error of
a single class-A, SNR-20 crossing 16.4 / 2.78 / 0.79 % (15 / 25 / 35 m; 42 runs each) against
42.2 / 12.3 / 3.3 % of ``r_error``, within the runs' scatter of the Cramér-Rao bound
(``benchmarks/information_bound.py``: 15.6 / 2.94 / 0.94 %); coverage of the 90 % interval per
span 94.8 / 91.3 / 92.9 % (252 runs each, SNR 10 / 20 / 50, classes A and C).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import scipy
from numpy.typing import NDArray

from ..errors import DataError
from .band_dft import BandDFT
from .inversion import ProfileInversion
from .load_share import load_sensitivity
from .noise import estimate_noise_sigma, residual_psd
from .objectives import RError, register_objective
from .record import AxleRecord
from .response import BridgeResponse
from .shared_steps import shared
from .uncertainty import (
    MODEL_TOLERANCE,
    Z_95,
    LikelihoodCurve,
    curve_minimum,
    level_interval,
    lr_quantile,
    standard_error,
)

__all__ = ["CrossingUncertainty", "WhittleLikelihood", "bridge_window"]

Float = np.float64
Complex = np.complex128


class CrossingUncertainty:
    """What :meth:`WhittleLikelihood.uncertainty` finds (a plain record; see the attributes).

    Attributes
    ----------
    damping : float
        Minimum of ℓ on the fine grid [-].
    interval : (float, float)
        90 % interval [-] (clipped to the grid when open).
    closed : bool
    std : float
        Standard error [-] (half-width / 1.645).
    noise : (float, float)
        σ̂ of the front and rear accelerometer [m/s²].
    curve : LikelihoodCurve
    """

    __slots__ = ("closed", "curve", "damping", "interval", "noise", "std")

    def __init__(
        self,
        damping: float,
        interval: tuple[float, float],
        closed: bool,
        noise: tuple[float, float],
        curve: LikelihoodCurve,
    ) -> None:
        self.damping = damping
        self.interval = interval
        self.closed = closed
        self.std = standard_error(*interval)
        self.noise = noise
        self.curve = curve

    @property
    def relative_width(self) -> float:
        """``(high − low)/damping`` [-]."""
        lo, hi = self.interval
        return (hi - lo) / self.damping if self.damping > 0 else math.inf


class WhittleLikelihood:
    """The ``"whittle"`` objective of one crossing (module docstring).

    Parameters
    ----------
    inv : ProfileInversion
        Steps 1-3 (its record must hold the **raw** accelerations; its options'
        ``likelihood`` field configures this objective).
    response : BridgeResponse
        Step 4 for the bridge model.
    """

    name = "whittle"

    def __init__(self, inv: ProfileInversion, response: BridgeResponse) -> None:
        self._setup(inv, response)
        lk = self.options
        spec = np.empty((self.grid.size, self.n_band), dtype=Complex)
        for s0 in range(0, self.grid.size, 12):
            spec[s0 : s0 + 12] = self._tapered_fft(self.r_error.differences(self.grid[s0 : s0 + 12]))
        self._spline = scipy.interpolate.CubicSpline(np.log(self.grid), spec, axis=0)
        self.xi_fine = np.geomspace(self.grid[0], self.grid[-1], lk.n_fine)
        if lk.n_bootstrap > 0:
            _, pilot, _ = curve_minimum(self.xi_fine, self.nll(self.xi_fine))
            self._bootstrap(pilot)
        self.nll_fine = self.nll(self.xi_fine)

    @classmethod
    def weighting(cls, inv: ProfileInversion, response: BridgeResponse, xi_pilot: float) -> WhittleLikelihood:
        """Only ℓ's weighting of a mismatch (:meth:`nll_of_differences`), its noise spectrum
        bootstrapped at ``xi_pilot``: no curve over ξ (e.g. for the bridge-position search,
        :func:`~.calibration.location.locate_bridge`)."""
        out = object.__new__(cls)
        out._setup(inv, response)
        count = min(out.options.n_bootstrap, _WEIGHTING_DRAWS)
        if count > 0:
            out._bootstrap(xi_pilot, count=count, smooth=_WEIGHTING_SMOOTH)
        m = out.window.size
        if out.n_band * m <= _DFT_SIZE:  # the band's bins by one product: cheaper than the FFT
            k = out.bins[:, None] * np.arange(m)[None, :]
            out._dft = np.asarray(np.exp(-2j * np.pi * (k % m) / m) * out.window[None, :], dtype=Complex)
        return out

    def _setup(self, inv: ProfileInversion, response: BridgeResponse) -> None:
        """σ̂, the taper, the band and the closed-form noise spectrum."""
        self.inv, self.response = inv, response
        opts = inv.options
        self.options = lk = opts.likelihood
        rec = inv.record
        fs = rec.sampling_rate
        if lk.noise_sigma is not None:
            self.sigma = np.array(lk.noise_sigma, dtype=float)
        else:
            self.sigma = estimate_noise_sigma(rec.acceleration, fs, band=lk.noise_band)
        top = float(self.sigma.max())
        # σ̂ = 0 (a noise-free synthetic record): only the spectrum's shape matters for ℓ's minimum
        sig = np.maximum(self.sigma, 1e-3 * top) if top > 0 else np.ones(2)
        self._sig = sig
        self.r_error = RError.of(inv, response)
        m = self.r_error.dv.size - 2
        if m < 16:
            raise DataError(f"too few samples on the bridge for the likelihood ({m + 2})")
        self.window = scipy.signal.windows.tukey(m, lk.taper) if lk.taper > 0 else np.ones(m)
        self.w2 = float(np.sum(self.window**2))
        freqs = np.fft.rfftfreq(m, 1.0 / fs)
        lo = max(lk.band[0], float(freqs[1]))
        self.bins = np.flatnonzero((freqs >= lo) & (freqs <= lk.band[1]))
        if self.bins.size < 2:
            raise DataError(f"fewer than 2 frequency bins in {lo:.3g}-{lk.band[1]:g} Hz on the bridge")
        self.freqs = freqs[self.bins]
        self.n_band = int(self.bins.size)
        self._band = BandDFT(m, first=int(self.bins[0]), count=self.n_band)
        self.grid = np.asarray(lk.grid, dtype=float)
        theory = residual_psd(inv.vehicle, rec.speed, fs, self.freqs, sig, lowpass=opts.lowpass)
        self.psd_theory = theory
        self.psd = theory if theory is not None else np.ones(self.n_band)
        self._mc: NDArray[Complex] | None = None
        self._dft: NDArray[Complex] | None = None  # the band's DFT (:meth:`weighting` only)
        #: Factor ≥ 1 by which the interval's threshold (and the curve's dispersion, for fusion)
        #: is widened for uncertainty outside the noise model (the calibration's,
        #: :mod:`.calibration.uncertainty`).
        self.inflation = 1.0
        #: Standard error [-] of the last :meth:`uncertainty` before the model-form floor (noise,
        #: widened by ``inflation``); the relative one of the loads (:mod:`.load_share`)
        self.noise_std = self.load_sd = math.nan
        #: ln ξ̂'s further move for a mismatch change [m], the wheels placed again (:mod:`.load_share`)
        self.position_shift: Callable[[NDArray[Float]], float] | None = None

    def _tapered_fft(self, d: NDArray[Float]) -> NDArray[Complex]:
        if self._dft is not None:
            return np.asarray(np.diff(d, 2, axis=-1) @ self._dft.T, dtype=Complex)
        return self._band(self.window * np.diff(d, 2, axis=-1))

    def spectrum(self, xis: NDArray[Float]) -> NDArray[Complex]:
        """Tapered spectrum ``X_k(ξ)`` on the band, (len(xis), n_band) [m]."""
        return np.asarray(self._spline(np.log(np.atleast_1d(xis))), dtype=Complex)

    def _bootstrap(self, xi_pilot: float, *, count: int | None = None, smooth: int = 1) -> None:
        """Noise spectrum and sandwich draws: white noise (σ̂) through steps 1-5 at ``xi_pilot``
        (``count`` draws: default the options' ``n_bootstrap``; ``smooth``: the periodogram averaged
        over that many neighbouring bins).

        The pipeline is affine in the accelerations, so the noise's own residual is that of a
        pure-noise record started at rest, with the static axle loads taken out of the forces."""
        lk, inv = self.options, self.inv
        n_draws = lk.n_bootstrap if count is None else count
        rng = np.random.default_rng(lk.seed)
        rec, offset = bridge_window(inv)
        rest = np.zeros(inv.initial_state.size)
        # the window's geometry (positions, comparison, linear correction), then every draw at once
        geometry = ProfileInversion(
            AxleRecord(np.zeros_like(rec.acceleration), rec.position, rec.sampling_rate, rec.t0),
            inv.vehicle,
            inv.span,
            rest,
            inv.options,
        )
        response = (
            self.response if offset == 0 and rec is inv.record else self.response.window(geometry, offset)
        )
        objective = RError(geometry, response)
        sig = self._sig

        def noise_motions() -> list[tuple[NDArray[Float], NDArray[Float]]]:
            """Each batch's ``(w_v, F_t)``: steps 1-3 of the seeded draws (not of the positions)."""
            out = []
            for s0 in range(0, n_draws, _DRAWS_PER_BATCH):
                n = min(_DRAWS_PER_BATCH, n_draws - s0)
                motion = geometry.unshared_motion(rng.standard_normal((n, *rec.acceleration.shape)) * sig)
                out.append((motion.wheel_displacement, motion.tyre_force))
            return out

        o = inv.options
        key = ("noise", lk.seed, n_draws, rec.acceleration.shape, sig.tobytes(), inv.vehicle, geometry.dt)
        batches = shared((*key, o.lowpass, o.gravity), noise_motions)
        mc = np.empty((n_draws, self.n_band), dtype=Complex)
        for s0, (w_v, tyre_force) in zip(range(0, n_draws, _DRAWS_PER_BATCH), batches, strict=True):
            dv = geometry.profile_difference(geometry.linear_correction(w_v))
            # the static loads are not noise: the noise's contact forces are −F_t
            draws = objective.for_records(dv, response.with_forces(-tyre_force))
            mc[s0 : s0 + w_v.shape[0]] = self._tapered_fft(draws.differences(np.array([xi_pilot])))[:, 0]
        self._mc = mc
        per = np.mean(np.abs(mc) ** 2, axis=0) / self.w2
        if smooth > 1:
            per = np.convolve(np.pad(per, smooth // 2, mode="edge"), np.ones(smooth) / smooth, mode="valid")
        floor = self.psd_theory if self.psd_theory is not None else 1e-6 * float(per.max())
        self.psd = np.maximum(per, floor)

    # -- the objective ---------------------------------------------------------------------------
    def nll(self, xis: NDArray[Float]) -> NDArray[Float]:
        """ℓ(ξ) for each damping ratio, (len(xis),) [-]."""
        x = self.spectrum(np.asarray(xis, dtype=float))
        return np.asarray(np.sum(np.abs(x) ** 2 / (self.w2 * self.psd), axis=-1), dtype=Float)

    def nll_of_differences(self, d: NDArray[Float]) -> NDArray[Float]:
        """ℓ of given mismatches ``d`` (..., n_front) [m] (e.g. the wheels shifted:
        :func:`~.calibration.location.position_correlation`), with this crossing's noise
        spectrum: (...,) [-]."""
        x = self._tapered_fft(np.asarray(d, dtype=float))
        return np.asarray(np.sum(np.abs(x) ** 2 / (self.w2 * self.psd), axis=-1), dtype=Float)

    def errors(self, xis: NDArray[Float]) -> NDArray[Float]:
        """ℓ for each damping ratio of ``xis`` (the Objective protocol)."""
        return self.nll(xis)

    def __call__(self, xi: float) -> float:
        return float(self.nll(np.array([xi]))[0])

    def shifted_minimum(self, delta: NDArray[Float]) -> float:
        """ξ minimising ℓ on the fine grid when the wheels' profile difference ``d`` of every ξ
        is shifted by ``delta`` (n_front,) [m] (another vehicle model's ``w_v``; the bridge part
        of ``d`` is unchanged)."""
        x = self.spectrum(self.xi_fine) + self._tapered_fft(np.asarray(delta, dtype=float))
        vals = np.sum(np.abs(x) ** 2 / (self.w2 * self.psd), axis=-1)
        return curve_minimum(self.xi_fine, vals)[1]

    @property
    def kappa_dof(self) -> float:
        """Draws behind :meth:`sandwich_factor` (its estimate's degrees of freedom; ``inf`` when
        it is not estimated: κ = 1)."""
        return float(self._mc.shape[0]) if self._mc is not None and self._mc.shape[0] >= 2 else math.inf

    def sandwich_factor(self, xi: float) -> float:
        """κ = realised variance of the score over its independent-bin value, from the bootstrap
        draws (1 without them)."""
        if self._mc is None or not math.isfinite(self.kappa_dof):
            return 1.0
        jac = self._spline(np.log(xi), 1)
        a = jac / (self.w2 * self.psd)
        score = np.real(self._mc @ np.conj(a))
        diag = 0.5 * np.sum(np.abs(a) ** 2 * np.abs(self._mc) ** 2, axis=1)
        den = float(np.sum(diag))
        return float(np.sum(score**2) / den) if den > 0 else 1.0

    def uncertainty(self) -> CrossingUncertainty:
        """The minimum of ℓ and its 90 % profile-likelihood interval (threshold ``½ q c κ``, ``q``
        the F(1, n_bootstrap) 90 % quantile: :func:`~.uncertainty.lr_quantile`), flattened by the
        model-form floor (:data:`~.uncertainty.MODEL_TOLERANCE`, module docstring of
        :mod:`.uncertainty`).

        The minimum is found on a zoomed grid around the fine grid's (2001 points over ±3 fine
        steps) and the stored curve is ``ℓ − ℓ_min`` with that minimum: zero at the estimate,
        whatever the fine grid's spacing (issue 22: the curve of a sharp noise-free minimum was
        stored relative to a lower, zoomed minimum than its own samples', and fusion read the
        offset as disagreement)."""
        xs, vals = self.xi_fine, self.nll_fine
        n = xs.size
        k = int(np.argmin(vals))
        a, b = max(k - 3, 0), min(k + 3, n - 1)
        zx = np.geomspace(xs[a], xs[b], 2001)
        zv = self.nll(zx)
        kz, xi_hat, f_min = curve_minimum(zx, zv)
        f_min = min(f_min, float(zv.min()), float(vals.min()))
        disp = f_min / self.n_band
        kappa = self.sandwich_factor(xi_hat)
        dof = self.kappa_dof
        base = 0.5 * lr_quantile(dof) * max(1.0, disp) * kappa * self.inflation

        def level_set(thr: float) -> tuple[float, float, bool]:
            if a == k - 3 and b == k + 3 and zv[0] - f_min > thr and zv[-1] - f_min > thr:
                # the interval within a few fine steps (a sharp minimum, e.g. noise-free data)
                lower, upper, _ = level_interval(zx, zv, kz, f_min, thr)
                return lower, upper, True  # the outer grid rises beyond both ends
            return level_interval(xs, vals, k, f_min, thr)

        lower, upper, closed = level_set(base)
        self.noise_std = standard_error(lower, upper)
        # the interval's standard error in ln ξ (a zero-width one counted as 1e-6 of the floor)
        s = math.log(upper / lower) / (2.0 * Z_95) if upper > lower > 0 else 0.0
        sd_p = self.options.load_uncertainty  # the configured loads' share (:mod:`.load_share`)
        g = load_sensitivity(self, xi_hat) if sd_p > 0.0 and math.isfinite(xi_hat) else np.zeros(2)
        self.load_sd = sd_p * math.hypot(*np.nan_to_num(g, nan=0.0))  # NaN (no stationary ξ̂): none
        sd_m = math.hypot(MODEL_TOLERANCE, self.load_sd)
        floor = 1.0 + (sd_m / max(s, 1e-6 * MODEL_TOLERANCE)) ** 2
        if floor > 1.0 + 1e-12:
            lower, upper, closed = level_set(base * floor)
        scale = max(1.0, disp) * self.inflation if self.inflation != 1.0 else disp
        curve = LikelihoodCurve(
            xi=xs,
            nll=np.maximum(vals - f_min, 0.0),
            dispersion=scale,
            kappa=kappa,
            n_band=self.n_band,
            kappa_dof=dof,
            floor=floor,
            model_sd=MODEL_TOLERANCE,
            load_sd=self.load_sd,
        )
        noise = (float(self.sigma[0]), float(self.sigma[1]))
        return CrossingUncertainty(xi_hat, (lower, upper), closed, noise, curve)


#: Draws of :meth:`WhittleLikelihood.weighting`'s noise spectrum, and the bins its periodogram is
#: averaged over (χ²₄₀/40 per bin: ±22 %; the weighting need not be the interval's).
_WEIGHTING_DRAWS, _WEIGHTING_SMOOTH = 4, 1
#: Largest DFT matrix (bins × samples) :meth:`WhittleLikelihood.weighting` keeps (8 MB).
_DFT_SIZE = 500_000
#: Bootstrap draws propagated together (memory: ~1 MB per draw and 10⁴ samples).
_DRAWS_PER_BATCH = 8

#: How long before the front wheel enters, and after the rear wheel leaves, the bootstrap's noise
#: records run, beyond the vehicle's settling time [s] (the low-pass' transients are ~10 ms).
_NOISE_LEAD = 0.1


def bridge_window(inv: ProfileInversion) -> tuple[AxleRecord, int]:
    """The part of ``inv``'s record a pure-noise record needs (for the bootstrap), and the index
    of its first sample in the record.

    At constant speed, ``D² d`` on the bridge does not depend on when the noise's integration
    started: a double integration started earlier only adds a random state at the entrance,
    whose drift is affine in time and removed by ``D²`` (and by the linear correction), and the
    bridge starts at rest when the first wheel enters. So the noise record can start the
    vehicle's settling time (plus :data:`_NOISE_LEAD`) before the entrance and end as long after
    the rear wheel leaves, instead of spanning the whole approach road: 2-3 times fewer samples in
    the calibrated chain. When the speed varies, the linear correction is fitted on the approach
    road, and the whole record is used.
    """
    rec = inv.record
    if inv.uses_approach:
        return rec, 0
    (t_in, _), (_, t_out) = inv._support_times()
    lead = inv.vehicle.settling_time + _NOISE_LEAD
    t = rec.elapsed
    start = int(np.searchsorted(t, t_in - lead))
    stop = int(np.searchsorted(t, t_out + _NOISE_LEAD)) + 1
    if start <= 0 and stop >= t.size:
        return rec, 0
    window = AxleRecord(
        rec.acceleration[start:stop], rec.position[start:stop], rec.sampling_rate, rec.time_at(t[start])
    )
    return window, start


register_objective(WhittleLikelihood.name, WhittleLikelihood)
