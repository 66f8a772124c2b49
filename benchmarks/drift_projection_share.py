"""How much of the bridge-section mismatch the drift projection removes (docs/calibration.md,
"Origin"): ``Σ d²`` of the paper's ``r_error`` and of ``r_error_projected`` at the true ξ, on two
bridges of their own, noise-free and at SNR 20 (noise seeds 11-13).

    .venv/bin/python benchmarks/drift_projection_share.py

Prints one row per crossing: span, speed, SNR, seed, ``Σ d²`` [m²], its projected part and the
share the projection (affine drift, cosines below ``BRIDGE_CUTOFF``) removes.
"""

from __future__ import annotations

import numpy as np

from vbi_core import AxleRecord, Bridge, Scenario, simulate_crossing
from vbi_core.identification import BridgeResponse, ProfileInversion, RError
from vbi_core.identification.calibration.location import DriftProjectedRError
from vbi_core.identification.options import IdentificationOptions

XI = 0.021
#: (span [m], second moment [m⁴], mass per length [kg/m], speed [m/s])
BRIDGES = ((20.0, 0.35, 21000.0, 17.0), (30.0, 1.1, 32000.0, 22.0))


def main() -> None:
    opts = IdentificationOptions()
    print("| span [m] | speed [m/s] | SNR | seed | Σd² [m²] | projected [m²] | removed |")
    print("|---|---|---|---|---|---|---|")
    for span, second_moment, mu, speed in BRIDGES:
        bridge = Bridge(span=span, second_moment=second_moment, mass_per_length=mu, damping_ratio=XI)
        for snr, seeds in ((0.0, (0,)), (20.0, (11, 12, 13))):
            for seed in seeds:
                sc = Scenario(bridge=bridge, speed=speed, approach=10.0, snr=snr, noise_seed=seed)
                rec, state0 = AxleRecord.from_crossing(simulate_crossing(sc))
                inv = ProfileInversion(rec, sc.vehicle, span, state0, opts)
                resp = BridgeResponse(inv, bridge, opts)
                plain = float(RError(inv, resp).errors(np.array([XI]))[0])
                proj = float(DriftProjectedRError(inv, resp).errors(np.array([XI]))[0])
                print(
                    f"| {span:g} | {speed:g} | {snr or '∞'} | {seed} | {plain:.3e} | {proj:.3e} |"
                    f" {100 * (1 - proj / plain):.1f} % |"
                )


if __name__ == "__main__":
    main()
