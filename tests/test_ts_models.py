"""TS models against the plant: exactness of the sector model, the zero-velocity diagnosis."""

import numpy as np
import pytest

import tsfuzzy as tsf


@pytest.fixture
def servo():
    return tsf.Servo.seed("lugre")


def test_sector_model_equals_the_plant_on_its_region(servo, rng):
    ts = tsf.sector_model(tsf.quasi_lpv(servo), {"v": (-0.5, 0.5)})
    assert ts.n_rules == 2 and ts.exact
    X = rng.normal(size=(500, 4)) * [0.1, 0.15, 2.0, 1e-3]
    X[:, 1] = np.clip(X[:, 1], -0.5, 0.5)
    U = rng.normal(size=(500, 1)) * 50
    np.testing.assert_allclose(ts.dynamics(X, U), servo.dynamics(0.0, X, U), rtol=1e-11, atol=1e-9)
    h = ts.memberships(X)
    np.testing.assert_allclose(h.sum(axis=-1), 1.0)
    assert np.all(h >= 0)
    # the bounds of theta are sigma0 * vmax / g(vmax), computed by hand
    g = 10 + 5 * np.exp(-((0.5 / 1e-3) ** 2))
    assert ts.info["theta_bounds"]["theta"]["hi"] == pytest.approx(1e4 * 0.5 / g)


def test_zero_velocity_rule_is_diagnosed(servo):
    ts = tsf.local_model(tsf.quasi_lpv(servo), {"v": [-0.1, -0.002, 0.0, 0.002, 0.1]})
    diag = ts.diagnose()
    bad = [d for d in diag if not d.stabilizable]
    assert [d.label for d in bad] == ["v=0"]
    (mode,) = bad[0].uncontrollable
    assert abs(mode.eigenvalue) < 1e-9
    assert mode.combination == "x - z"
    # rule 18 of the seed, written here by hand
    A18 = np.array([[0, 1, 0, 0], [0, -104, 1.25, -1e4], [0, -1.25 / 0.0281, -4.58 / 0.0281, 0], [0, 1, 0, 0]])
    np.testing.assert_allclose(ts.rules[2].A, A18)
    assert ts.info["approximation_error"] < 0.05


def test_local_memberships_triangular_and_gaussian(servo):
    for kind in ("triangular", "gaussian"):
        ts = tsf.local_model(tsf.quasi_lpv(servo), {"v": [-0.1, 0.0, 0.1]}, membership=kind)
        x = np.zeros((3, 4))
        x[:, 1] = [-0.1, 0.05, 0.1]
        h = ts.memberships(x)
        np.testing.assert_allclose(h.sum(-1), 1.0)
        if kind == "triangular":
            np.testing.assert_allclose(h, [[1, 0, 0], [0, 0.5, 0.5], [0, 0, 1]], atol=1e-12)
            assert ts.pairs == ((0, 1), (1, 2)) and ts.max_active == 2


def test_static_friction_has_no_exact_form():
    with pytest.raises(tsf.NoExactModelError, match="bounded"):
        tsf.quasi_lpv(tsf.Servo.seed("stribeck"))


@pytest.mark.parametrize("region, match", [({"v": (0.5, -0.5)}, "inverted"), ({"w": (0, 1)}, "states"),
                                           ({"v": (0, float("inf"))}, "finite"), ({}, "non-empty")])
def test_bad_regions(servo, region, match):
    with pytest.raises(tsf.RegionError, match=match):
        tsf.sector_model(tsf.quasi_lpv(servo), region)


def test_rulewise_lqr_refuses_the_zero_velocity_rule(servo):
    ts = tsf.local_model(tsf.quasi_lpv(servo), {"v": [-0.1, 0.0, 0.1]})
    with pytest.raises(tsf.NotStabilizableError, match=r"v=0.*x - z"):
        tsf.rulewise_lqr(ts, np.eye(4), [[1e-3]])
    gains = tsf.rulewise_lqr(ts, np.eye(4), [[1e-3]], allow_unstabilizing=True)
    assert gains.stabilizing == (True, False, True) and gains.no_lqr == (False, True, False)
    assert "has no LQR gain" in gains.reasons[1] and "controllable part" in gains.reasons[1]
    # its stand-in, by hand: the uncontrollable direction is x - z (w = (1, 0, 0, -1): w^T A = 0, w^T B = 0),
    # so the controllable part lives on the basis (x + z)/sqrt 2, v, i; scipy's Riccati solution there
    from scipy.linalg import solve_continuous_are

    A, B = ts.rules[1].A, ts.rules[1].B
    Vc = np.array([[1, 0, 0, 1], [0, np.sqrt(2), 0, 0], [0, 0, np.sqrt(2), 0]]).T / np.sqrt(2)
    Ac, Bc = Vc.T @ A @ Vc, Vc.T @ B
    Pc = solve_continuous_are(Ac, Bc, Vc.T @ Vc, 1e-3 * np.eye(1))
    K_hand = (Bc.T @ Pc / 1e-3) @ Vc.T
    K = np.asarray(gains)[1]
    np.testing.assert_allclose(K, K_hand, rtol=1e-6)
    assert K[0, 0] == pytest.approx(K[0, 3], rel=1e-9)  # blind to x - z, which no input moves
    lam = np.sort_complex(gains.closed_loop_eigenvalues[1])
    expected = np.sort_complex(np.r_[np.linalg.eigvals(Ac - Bc @ (Bc.T @ Pc / 1e-3)), 0.0])
    np.testing.assert_allclose(lam, expected, atol=1e-6 * np.abs(expected).max())


@pytest.mark.parametrize("Q, R, match", [(-np.eye(4), [[1.0]], "semidefinite"), (np.eye(4), [[0.0]], "definite"),
                                         (np.eye(3), [[1.0]], r"\(4, 4\)"), (np.eye(4) * np.nan, [[1.0]], "NaN")])
def test_bad_weights(servo, Q, R, match):
    ts = tsf.sector_model(tsf.quasi_lpv(servo), {"v": (-0.5, 0.5)})
    with pytest.raises(ValueError, match=match):
        tsf.rulewise_lqr(ts, Q, R)


def test_from_matrices_shapes():
    with pytest.raises(tsf.ShapeError, match=r"A_2 must have shape \(2, 2\)"):
        tsf.TSModel.from_matrices([np.eye(2), np.eye(3)], [np.ones((2, 1))])
    with pytest.raises(tsf.ShapeError, match="NaN"):
        tsf.TSModel.from_matrices([np.eye(2) * np.nan], [np.ones((2, 1))])
