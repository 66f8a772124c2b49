"""How much one crossing can tell about ξ: the Cramér-Rao bound of the Fig. 13 setup (issue 12).

    .venv/bin/python benchmarks/information_bound.py --cache DIR [--draws 1500] [--workers 2]

The data of steps 1-5 that depend on ξ are the wheels' profile difference ``d(ξ)`` on the bridge
(the road cancels in it; the sum of the two profiles is the road itself, which is unknown). Its
noise is the accelerometers' white noise pushed through steps 1-5, a Gaussian vector whatever the
estimator. So for ``y = T d`` (``T``: second difference, 8th-order Butterworth low-pass at
``--cutoff`` applied forwards and backwards, every ``q``-th sample at about ``--rate``; the band
test of the report found no information on ξ above 15 Hz) with covariance ``Σ`` the Fisher
information of ξ is (e.g. Kay 1993, *Fundamentals of Statistical Signal Processing I*, eq. 3.31)

    ``I(ξ) = (∂μ/∂ξ)ᵀ Σ⁻¹ (∂μ/∂ξ)``,

and no unbiased estimator using ``y`` has a standard deviation below ``I^−½``. ``Σ`` is the sample
covariance of ``--draws`` pure-noise records (σ as measured on the crossing's first noisy record)
through steps 1-5 at the true ξ (taken as independent of ξ), its inverse corrected for the sample
size by ``(n − p − 1)/n`` (the mean of an inverse Wishart);
``∂μ/∂ξ`` a central difference of ``T d(ξ)``. For an unbiased estimator with the bound's variance
the mean absolute error is ``sqrt(2/π) I^−½`` (Gaussian). Fused, the crossings' informations add:
the bound of any fusion of per-crossing likelihoods (not of a joint model of several crossings
sharing one road, which would add contrasts between their profiles).

Per span (class A, SNR 20, 21 speeds × 2 noise seeds, honest data from ``validate_uncertainty``'s
cache, known initial state, 100 Hz low-pass) the script prints the bound's mean absolute error
beside what the default ``whittle`` estimator achieves and what the generalised least squares
with this ``Σ`` (the exact Gaussian likelihood of ``y``, an oracle: Σ from ``--draws`` records)
achieves on the same records; then the bound of N fused crossings at N distinct random speeds
(300 draws, as ``validate_uncertainty``). The noisy records are ``validate_uncertainty``'s
(its noise seeds), so its Fig. 13 errors are those printed here for ``whittle``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import scipy.interpolate
import scipy.signal
import validate_uncertainty as vu
from numpy.typing import NDArray

from vbi_core import AxleRecord, IdentificationOptions
from vbi_core.identification.inversion import ProfileInversion
from vbi_core.identification.likelihood import WhittleLikelihood, bridge_window
from vbi_core.identification.objectives import RError
from vbi_core.identification.response import BridgeResponse
from vbi_core.identification.uncertainty import curve_minimum
from vbi_core.studies.cases import Case

SNR = 20.0
SEEDS = (0, 1)


def band_operator(fs: float, cutoff: float, rate: float) -> Any:
    """``T``: second difference, zero-phase low-pass at ``cutoff``, every q-th sample (last axis)."""
    q = max(1, round(fs / rate))
    sos = scipy.signal.butter(8, cutoff, fs=fs, output="sos")

    def apply(d: NDArray[np.float64]) -> NDArray[np.float64]:
        x = scipy.signal.sosfiltfilt(sos, np.diff(d, 2, axis=-1), axis=-1)
        return np.asarray(x[..., q // 2 :: q])

    return apply


def noise_differences(wl: WhittleLikelihood, xi: float, n: int, seed: int) -> NDArray[np.float64]:
    """``d(ξ)`` of ``n`` pure-noise records (the likelihood's σ̂, white) through steps 1-5, (n, m)."""
    inv = wl.inv
    rng = np.random.default_rng(seed)
    rec, offset = bridge_window(inv)
    zero = AxleRecord(np.zeros_like(rec.acceleration), rec.position, rec.sampling_rate, rec.t0)
    geometry = ProfileInversion(zero, inv.vehicle, inv.span, np.zeros(inv.initial_state.size), inv.options)
    response = wl.response if offset == 0 and rec is inv.record else wl.response.window(geometry, offset)
    objective = RError(geometry, response)
    out = []
    for s0 in range(0, n, 8):
        noise = rng.standard_normal((min(8, n - s0), *rec.acceleration.shape)) * wl._sig
        motion = geometry.motion(noise)
        dv = geometry.profile_difference(geometry.linear_correction(motion.wheel_displacement))
        draws = objective.for_records(dv, response.with_forces(-motion.tyre_force))
        out.append(draws.differences(np.array([xi]))[:, 0])
    return np.concatenate(out)


def noise_seed(speed: float, index: int) -> int:
    """The noise seed of ``validate_uncertainty`` (so the estimators' errors are its runs')."""
    return 1000 * index + round(10 * speed) + int(SNR)


@dataclasses.dataclass(frozen=True)
class Fisher:
    """ξ's Fisher information from ``y = T d`` of one crossing, and what it is made of."""

    info: float  # I(ξ) [1/ξ²]
    p: int  # dim y
    op: Any  # T
    chol: NDArray[np.float64]  # Cholesky factor of Σ⁻¹ (the GLS whitening)
    signal_rms: float  # rms of ∂μ/∂ξ [m per unit ξ, after T]
    noise_rms: float  # sqrt(mean diag Σ) [m, after T]


def fisher(wl: WhittleLikelihood, draws: int, cutoff: float, rate: float, seed: int) -> Fisher:
    """``I(ξ) = ∂μᵀ Σ⁻¹ ∂μ`` at the true ξ (:data:`vu.XI`): Σ from ``draws`` pure-noise records
    with ``wl``'s σ (:func:`noise_differences`), ∂μ a central difference of ``wl``'s r_error."""
    op = band_operator(wl.inv.record.sampling_rate, cutoff, rate)
    y = op(noise_differences(wl, vu.XI, draws, seed=seed))
    n, p = y.shape
    cov = y.T @ y / n
    s_inv = np.linalg.inv(cov) * (n - p - 1) / n
    h = 1e-3 * vu.XI
    d = op(wl.r_error.differences(np.array([vu.XI - h, vu.XI + h])))
    dmu = (d[1] - d[0]) / (2 * h)
    return Fisher(
        info=float(dmu @ s_inv @ dmu),
        p=p,
        op=op,
        chol=np.linalg.cholesky(s_inv),
        signal_rms=float(np.sqrt(np.mean(dmu**2))),
        noise_rms=float(np.sqrt(np.mean(np.diag(cov)))),
    )


def gls_estimate(wl: WhittleLikelihood, f: Fisher) -> float:
    """The oracle estimator: GLS with ``f``'s Σ on ``wl``'s record, minimised as the likelihood is
    (a spline in ln ξ over its grid)."""
    whitened = f.op(wl.r_error.differences(wl.grid)) @ f.chol
    spline = scipy.interpolate.CubicSpline(np.log(wl.grid), whitened, axis=0)
    return curve_minimum(wl.xi_fine, np.sum(spline(np.log(wl.xi_fine)) ** 2, axis=-1))[1]


def crossing(job: tuple[str, float, int, float, float]) -> list[dict[str, Any]]:
    """The bound of one crossing (its first noise seed's σ̂) and both estimators on every seed."""
    from threadpoolctl import threadpool_limits

    span, speed, draws, cutoff, rate = job
    model = Case(span=span, damping=vu.XI).scenario()
    opts = IdentificationOptions(lowpass=100.0)
    out: list[dict[str, Any]] = []
    f: Fisher | None = None
    for index in SEEDS:
        rec, x0 = vu.noisy_record(span, "A", speed, SNR, noise_seed(speed, index))
        with threadpool_limits(limits=1, user_api="blas"):
            inv = ProfileInversion(rec, model.vehicle, model.bridge.span, x0, opts)
            wl = WhittleLikelihood(inv, BridgeResponse(inv, model.bridge, opts))
            whittle = wl.uncertainty().damping
            if f is None:
                f = fisher(wl, draws, cutoff, rate, seed=round(10 * speed))
            gls = gls_estimate(wl, f)
        out.append({"span": span, "speed": speed, "info": f.info, "p": f.p, "whittle": whittle, "gls": gls})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", type=Path, required=True, help="validate_uncertainty's crossing cache")
    ap.add_argument("--draws", type=int, default=1500)
    ap.add_argument("--cutoff", type=float, default=30.0, help="band of y [Hz]")
    ap.add_argument("--rate", type=float, default=64.0, help="sampling rate of y [Hz]")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--spans", nargs="+", default=list(vu.SPANS))
    args = ap.parse_args()
    vu.CACHE = args.cache
    args.cache.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    jobs = [(s, v, args.draws, args.cutoff, args.rate) for s in args.spans for v in vu.SPEEDS]
    with ProcessPoolExecutor(args.workers, initializer=_set_cache, initargs=(args.cache,)) as ex:
        res = [r for runs in ex.map(crossing, jobs) for r in runs]
    c = math.sqrt(2.0 / math.pi) * 100.0 / vu.XI  # mean |error| in % of ξ per standard deviation
    print(f"## One crossing: class A, SNR {SNR:g}, {len(vu.SPEEDS)} × {len(SEEDS)} runs, {args.draws} draws")
    print("| span | runs | dim y | bound: MAE % | whittle MAE % | GLS (oracle Σ) MAE % | whittle / bound |")
    print("|---|---|---|---|---|---|---|")
    for span in args.spans:
        rs = [r for r in res if r["span"] == span]
        bound = float(np.mean([c / math.sqrt(r["info"]) for r in rs]))
        w = float(np.mean([vu.err(r["whittle"]) for r in rs]))
        g = float(np.mean([vu.err(r["gls"]) for r in rs]))
        dims = f"{min(r['p'] for r in rs)}-{max(r['p'] for r in rs)}"
        print(f"| {span} | {len(rs)} | {dims} | {bound:.2f} | {w:.2f} | {g:.2f} | {w / bound:.2f} |")
    print("\n## Fused: N distinct random speeds, 300 draws (information adds)")
    print("| span | N | bound: MAE % |")
    print("|---|---|---|")
    for span in args.spans:
        info = {
            v: np.mean([r["info"] for r in res if r["span"] == span and r["speed"] == v]) for v in vu.SPEEDS
        }
        speeds = list(vu.SPEEDS)
        rng = np.random.default_rng(2024)
        for n in (1, 2, 5, 10, 20):
            sd = [
                1.0 / math.sqrt(sum(info[speeds[i]] for i in rng.choice(len(speeds), size=n, replace=False)))
                for _ in range(300)
            ]
            print(f"| {span} | {n} | {c * float(np.mean(sd)):.2f} |")
    print(f"\n{time.perf_counter() - t0:.0f} s")


def _set_cache(cache: Path) -> None:
    vu.CACHE = cache


if __name__ == "__main__":
    main()
