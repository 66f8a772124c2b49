"""The drift projection's basis spans its columns, a dependent one left out without a trace."""

from __future__ import annotations

import numpy as np

from vbi_core.identification.calibration.projection import drift_basis


def _projector(q: np.ndarray) -> np.ndarray:
    return q @ q.T


def test_a_column_dependent_on_the_others_changes_nothing_in_the_basis() -> None:
    """At a steady speed the rear wheel's time is the front's plus a constant. Its column in the
    QR was rounding noise, and the cosines after it were made orthogonal to that noise: the basis
    projected out a different direction for positions 1e-14 m apart (a hostile tester's bag,
    session 35), and the approach fit moved by a standard error."""
    t = np.arange(2000) / 256.0
    plain = drift_basis(t, 2.0)
    for seed in range(3):
        wiggle = 1e-15 * np.random.default_rng(seed).standard_normal(t.size)
        q = drift_basis(t, 2.0, [t + 0.2 + wiggle])
        assert q.shape == plain.shape
        np.testing.assert_allclose(_projector(q), _projector(plain), rtol=0, atol=1e-12)


def test_an_independent_column_is_kept() -> None:
    t = np.arange(2000) / 256.0
    rear = t + 0.2 + 0.05 * np.sin(0.3 * t)  # a varying speed
    q = drift_basis(t, 2.0, [rear])
    assert q.shape[1] == drift_basis(t, 2.0).shape[1] + 1
    np.testing.assert_allclose(q.T @ q, np.eye(q.shape[1]), rtol=0, atol=1e-12)
    resid = rear - q @ (q.T @ rear)
    assert np.abs(resid).max() < 1e-10
