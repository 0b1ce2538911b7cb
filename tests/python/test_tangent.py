"""The consistent tangent: Joint.step(..., tangent=True) and Joint3D.step(..., tangent=True)
(docs/implicit.md) against central differences of the step itself, for the
paper's relation and (2D; 3D refuses) with every extension on."""
import numpy as np
import pytest

import infilljoint as ij
import reference_ext as RX

P = ij.Parameters()
TOL = 1e-10


def joint(tau, sigma):
    return ij.Joint(P, tau=tau, sigma=sigma, u=0.3, gamma=0.1)


def end(tau, sigma, dg, du):
    j = joint(tau, sigma)
    j.step(dg, du, TOL)
    return np.array([j.tau, j.sigma])


def fd(tau, sigma, dg, du, rel=1e-4):
    h = rel * np.hypot(dg, du)
    cols = []
    for e in ((h, 0.0), (0.0, h)):
        cols.append((end(tau, sigma, dg + e[0], du + e[1]) - end(tau, sigma, dg - e[0], du - e[1])) / (2 * h))
    return np.column_stack(cols)


@pytest.mark.parametrize(
    "tau,sigma,dg,du",
    [(0.1, 1.0, 1e-3, 0.0), (-0.2, 2.0, 5e-3, 1e-3), (0.3, 0.8, -2e-3, -5e-4), (0.05, 1.5, 1e-4, 3e-4),
     (0.1, 0.5, 0.0, 2e-3), (0.5, 1.0, 0.05, 0.0)],
)
def test_tangent_matches_central_differences(tau, sigma, dg, du):
    j = joint(tau, sigma)
    D = j.step(dg, du, TOL, tangent=True)
    assert D.shape == (2, 2)
    F = fd(tau, sigma, dg, du)
    # the stencil is clean when two widths agree
    assert np.abs(F - fd(tau, sigma, dg, du, 2e-4)).max() <= 1e-6 * np.abs(F).max()
    assert np.abs(D - F).max() <= 1e-4 * np.abs(F).max()


def test_same_state_as_step_and_stats():
    a, b = joint(0.2, 1.0), joint(0.2, 1.0)
    assert a.step(0.01, 0.002, TOL) is None
    b.step(0.01, 0.002, TOL, tangent=True)
    assert (a.tau, a.sigma, a.u, a.gamma, a.opening) == (b.tau, b.sigma, b.u, b.gamma, b.opening)
    assert b.last_stats["substeps"] >= 1


def test_open_joint_tangent_is_exactly_zero():
    j = joint(0.1, 0.5)
    D = j.step(0.01, -1.0, TOL, tangent=True)
    assert j.is_open and np.all(D == 0.0)


def test_zero_increment_is_the_direction_mean():
    j = joint(0.2, 1.0)
    Pp, Pm = ij.moduli(P, 0.2, 1.0)
    assert np.array_equal(j.step(0.0, 0.0, TOL, tangent=True), 0.5 * (Pp + Pm))


def test_bad_input_keeps_state():
    j = joint(0.2, 1.0)
    with pytest.raises(ValueError):
        j.step(float("nan"), 0.0, TOL, tangent=True)
    assert (j.tau, j.sigma) == (0.2, 1.0)


@pytest.mark.parametrize("tau,q", [((0.1, -0.05), (1e-3, 4e-4, 2e-4)), ((0.2, 0.2), (2e-3, 2e-3, 0.0)),
                                   ((0.0, 0.0), (1e-3, -1e-3, 1e-3))])
def test_3d_tangent_matches_central_differences(tau, q):
    def end3(dq):
        j = ij.Joint3D(P, tau=tau, sigma=1.0)
        j.step(*(np.array(q) + dq), tol=TOL)
        return np.array([j.tau1, j.tau2, j.sigma])

    j = ij.Joint3D(P, tau=tau, sigma=1.0)
    D = j.step(*q, tol=TOL, tangent=True)
    assert D.shape == (3, 3)
    h = 1e-4 * np.linalg.norm(q)
    F = np.column_stack([(end3(h * e) - end3(-h * e)) / (2 * h) for e in np.eye(3)])
    assert np.abs(D - F).max() <= 1e-4 * np.abs(F).max()


#: DEM-like constants with every extension on (as tests/cpp/test_extensions.cpp)
PX = ij.Parameters(phi_deg=40.0, phi_c_deg=25.0, G_gamma0=13.0, G_gammaf=2.7, N_gamma0=8.0, N_gamma_dil=5.7,
                   G_u_max_plus=12.5, G_u_max_minus=24.0, dphi_deg=4.0, G_gamma0_exponent=0.4,
                   G_gammaf_exponent=0.2, line_dilatancy=0.45, dilatancy_slide=2.5, stress_dilatancy=0.4,
                   dilatancy_below_line=0.8)


def end_ext(tau, sigma, slide, dg, du):
    j = ij.Joint(PX, tau=tau, sigma=sigma, slide=slide)
    j.step(dg, du, TOL)
    return np.array([j.tau, j.sigma])


@pytest.mark.parametrize(
    "x,sigma,slide,dg,du",
    [(0.5, 1.0, 0.0, 1e-3, 0.0), (1.0, 2.0, 0.0, 5e-3, 1e-3), (1.0, 2.0, 3.0, 2e-3, -5e-4),
     (0.9, 1.0, 1.0, 5e-3, 2e-2), (-0.5, 0.8, 0.0, -2e-3, -5e-4)],
    ids=["below", "on the line", "after sliding", "onto the line", "mirrored"],
)
def test_extended_tangent_matches_central_differences(x, sigma, slide, dg, du):
    # x of the curved line t(sigma, slide) (1: on it; the core snaps the last ulp)
    tau = x * sigma * RX.law(PX, sigma, slide)["t"]
    j = ij.Joint(PX, tau=tau, sigma=sigma, slide=slide)
    D = j.step(dg, du, TOL, tangent=True)
    k = ij.Joint(PX, tau=tau, sigma=sigma, slide=slide)
    k.step(dg, du, TOL)
    assert (j.tau, j.sigma, j.u, j.gamma, j.slide) == (k.tau, k.sigma, k.u, k.gamma, k.slide)
    cols = []
    for rel in (1e-4, 2e-4):
        h = rel * np.hypot(dg, du)
        cols.append(np.column_stack([(end_ext(tau, sigma, slide, dg + e[0], du + e[1])
                                      - end_ext(tau, sigma, slide, dg - e[0], du - e[1])) / (2 * h)
                                     for e in ((h, 0.0), (0.0, h))]))
    F = cols[0]
    assert np.abs(F - cols[1]).max() <= 1e-6 * np.abs(F).max()
    assert np.abs(D - F).max() <= 1e-5 * np.abs(F).max()


def test_extended_3d_tangent_is_refused_and_keeps_the_state():
    j = ij.Joint3D(PX, tau=(0.2, 0.1), sigma=1.0)
    before = (j.tau1, j.tau2, j.sigma, j.u)
    with pytest.raises(ValueError, match="3D consistent tangent"):
        j.step(1e-3, 0.0, 0.0, tol=TOL, tangent=True)
    assert (j.tau1, j.tau2, j.sigma, j.u) == before
