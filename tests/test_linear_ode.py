"""The exact one-step solutions of the vehicle models' linear ODEs against scipy's ``lsim``
(an independent solution for inputs linear between samples: the matrix exponential)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import scipy.signal
from numpy.typing import NDArray

from vbi_core.models.linear_ode import free_response, modal_response


def _lsim(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    inputs: list[NDArray[np.float64]],
    dt: float,
    x0: NDArray[np.float64],
) -> NDArray[np.float64]:
    n = inputs[0].shape[-1]
    system = scipy.signal.StateSpace(a, b, np.eye(a.shape[0]), np.zeros((a.shape[0], b.shape[1])))
    _, y, _ = scipy.signal.lsim(system, np.stack(inputs, axis=-1), np.arange(n) * dt, X0=x0, interp=True)
    return np.asarray(y.T)


@pytest.mark.parametrize(
    "a",
    [
        # an underdamped body on its suspension (two complex pairs: bounce and pitch)
        np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-40.0, 5, -2, 0.3], [6, -90, 0.2, -3]]),
        # one pair and two real modes (a heavily damped second one)
        np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-40.0, 5, -2, 0.3], [6, -90, 0.2, -30]]),
        # overdamped only: real eigenvalues
        np.array([[0, 1.0], [-1, -10]]),
    ],
    ids=["two-pairs", "pair-and-real", "real"],
)
def test_the_modal_solution_equals_the_matrix_exponential_for_inputs_linear_between_samples(
    a: NDArray[np.float64],
) -> None:
    rng = np.random.default_rng(7)
    n_state = a.shape[0]
    b = rng.standard_normal((n_state, 3))
    dt = 1.0 / 512
    t = np.arange(400) * dt
    inputs = [np.sin(2 * np.pi * f * t) + 0.1 * rng.standard_normal(t.size) for f in (1.0, 2.5, 4.0)]
    x0 = rng.standard_normal((n_state,))
    got = np.array(modal_response(a, b, inputs, dt, x0))
    want = _lsim(a, b, inputs, dt, x0)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * np.abs(want).max())


def test_the_modal_solution_is_vectorised_over_leading_axes() -> None:
    a = np.array([[0, 1.0], [-30, -1]])
    b = np.array([[0.0], [1.0]])
    rng = np.random.default_rng(3)
    u = rng.standard_normal((3, 200))
    both = modal_response(a, b, [u], 1e-3, np.array([0.1, 0.0]))
    for i in range(3):
        one = modal_response(a, b, [u[i]], 1e-3, np.array([0.1, 0.0]))
        np.testing.assert_allclose(both[0][i], one[0], rtol=1e-13, atol=1e-15)


def _critically_damped(rng: np.random.Generator) -> NDArray[np.float64]:
    """A 4-state system with two critically damped modes (repeated eigenvalues, defective: no
    basis of eigenvectors), mixed by a random similarity transform."""
    blocks = np.zeros((4, 4))
    for i, w in enumerate((6.0, 11.0)):
        blocks[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] = [[0.0, 1.0], [-(w**2), -2.0 * w]]
    s = rng.standard_normal((4, 4)) + 3.0 * np.eye(4)
    return np.asarray(s @ blocks @ np.linalg.inv(s))


@pytest.mark.parametrize("offset", [0.0, 1e-10, 1e-6], ids=["defective", "nearly-1e-10", "nearly-1e-6"])
def test_a_critically_damped_body_is_solved_as_the_matrix_exponential_solves_it(offset: float) -> None:
    rng = np.random.default_rng(5)
    a = _critically_damped(rng)
    a = a + offset * np.diag([1.0, -1.0, 0.5, -0.5])  # split the repeated eigenvalues a little
    b = rng.standard_normal((4, 2))
    dt = 1.0 / 512
    t = np.arange(600) * dt
    inputs = [np.sin(2 * np.pi * 1.5 * t), 0.2 * rng.standard_normal(t.size)]
    x0 = rng.standard_normal(4)
    got = np.array(modal_response(a, b, inputs, dt, x0))
    want = _lsim(a, b, inputs, dt, x0)
    # exactly defective, the modal coordinates alone were 0.06 of the peak off (measured): the
    # states are then stepped in the original coordinates
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-10 * np.abs(want).max())
    # vectorised over leading axes the same way
    both = modal_response(a, b, [np.stack([u, 2.0 * u]) for u in inputs], dt, x0)
    np.testing.assert_allclose(both[0][0], got[0], rtol=1e-11, atol=1e-15)  # stepped: 600 rounding steps


@pytest.mark.parametrize("case", ["two-pairs", "pair-and-real", "defective", "nearly-1e-10", "nearly-1e-6"])
def test_the_free_response_is_the_matrix_exponential_from_each_unit_state(case: str) -> None:
    rng = np.random.default_rng(11)
    split = {"nearly-1e-10": 1e-10, "nearly-1e-6": 1e-6}.get(case, 0.0) * np.diag([1.0, -1.0, 0.5, -0.5])
    a = {
        "two-pairs": np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-40.0, 5, -2, 0.3], [6, -90, 0.2, -3]]),
        "pair-and-real": np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-40.0, 5, -2, 0.3], [6, -90, 0.2, -30]]),
    }.get(case, _critically_damped(rng) + split)
    # (nearly defective, the modal coordinates were 2.6e-7 of the peak off at cond V = 4.7e6:
    # such a body is stepped)
    c = rng.standard_normal((2, 4))
    dt, n = 1.0 / 512, 700
    got = free_response(a, c, n, dt)
    assert got.shape == (4, n, 2)
    want = np.stack([c @ scipy.linalg.expm(a * m * dt) for m in range(n)])  # (n, outputs, states)
    want = want.transpose(2, 0, 1)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-11 * np.abs(want).max())
