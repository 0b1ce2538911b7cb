"""The 3D form (two shear components): ij.Joint3D, docs/block-code.md.

The shear increment splits along the current shear stress (the paper's 2D
relation) and across it (tau turns at G_gamma0, |tau| kept)."""
import math

import numpy as np
import pytest

import infilljoint as ij

P = ij.Parameters()
T = P.tan_phi


def path_2d(rng, n=60):
    """A 2D path with loading, reversals and normal increments (mm)."""
    steps = [(0.0, 0.05)] * 4  # close to about 1 MPa
    for _ in range(n):
        steps.append((rng.uniform(-0.02, 0.05), rng.uniform(-0.004, 0.004)))
    return steps


@pytest.mark.parametrize("angle_deg", [0.0, 30.0, 90.0, 135.0, 200.0, 287.0])
def test_reduces_to_2d_for_a_fixed_shear_direction(angle_deg):
    a = math.radians(angle_deg)
    n1, n2 = math.cos(a), math.sin(a)
    j2, j3 = ij.Joint(P), ij.Joint3D(P)
    for dg, du in path_2d(np.random.default_rng(7)):
        j2.step(dg, du)
        j3.step(dg * n1, dg * n2, du)
        tau_along = j3.tau1 * n1 + j3.tau2 * n2
        tau_across = -j3.tau1 * n2 + j3.tau2 * n1
        scale = 1.0 + abs(j2.tau)
        assert tau_along == pytest.approx(j2.tau, abs=1e-12 * scale)
        assert abs(tau_across) <= 1e-12 * scale
        assert j3.sigma == pytest.approx(j2.sigma, rel=1e-12, abs=1e-14)
        assert j3.u == pytest.approx(j2.u, rel=1e-12, abs=1e-14)
        assert j3.sliding == j2.sliding and j3.is_open == j2.is_open


@pytest.mark.parametrize("angle_deg", [20.0, 135.0])
@pytest.mark.parametrize("K", [0.0, 5.0])
def test_reduces_to_the_2d_cnl_cns_driver(angle_deg, K):
    a = math.radians(angle_deg)
    r = ij.drive(P, [ij.CNS(gamma=1.5, stiffness=K)], start=ij.Joint(P, sigma=1.0), points=150)
    j = ij.Joint3D(P, sigma=1.0)
    for k in range(1, 151):
        dg = r.gamma[k] - r.gamma[k - 1]
        j.step_cns(dg * math.cos(a), dg * math.sin(a), stiffness=K)
        assert math.hypot(*j.tau) == pytest.approx(r.tau[k], rel=1e-9)
        assert j.sigma == pytest.approx(r.sigma[k], rel=1e-9)
        assert j.u == pytest.approx(r.u[k], rel=1e-9, abs=1e-12)


def rotate(v, a):
    c, s = math.cos(a), math.sin(a)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1])


def wiggly_path(rng, n=80):
    """Turning shear with reversals, away from the apex (sigma stays > 0.3)."""
    steps = []
    for _ in range(n):
        steps.append((rng.uniform(-0.01, 0.02), rng.uniform(-0.015, 0.015), rng.uniform(-0.0005, 0.002)))
    return steps


@pytest.mark.parametrize("angle_deg", [37.0, 90.0, 211.0])
def test_isotropic_rotating_the_path_rotates_the_response(angle_deg):
    a = math.radians(angle_deg)
    base = ij.Joint3D(P, tau=(0.2, 0.1), sigma=1.0)
    rot = ij.Joint3D(P, tau=rotate((0.2, 0.1), a), sigma=1.0)
    for dg1, dg2, du in wiggly_path(np.random.default_rng(11)):
        # Equal to the integration tolerance (rounding in the rotated frame
        # changes the substep choices), here 1e-10 with floors sigma_ref and
        # sigma_ref / N_u0.
        base.step(dg1, dg2, du, tol=1e-10)
        rot.step(*rotate((dg1, dg2), a), du, tol=1e-10)
        t = rotate(base.tau, a)
        assert rot.tau1 == pytest.approx(t[0], abs=1e-8)
        assert rot.tau2 == pytest.approx(t[1], abs=1e-8)
        assert rot.sigma == pytest.approx(base.sigma, rel=1e-8, abs=1e-8)
        assert rot.u == pytest.approx(base.u, rel=1e-8, abs=1e-8 / P.N_u0)
        assert base.sigma > 0.3


def test_never_leaves_the_mohr_coulomb_cone():
    rng = np.random.default_rng(3)
    j = ij.Joint3D(P, sigma=1.0)
    for _ in range(400):
        j.step(rng.uniform(-0.05, 0.08), rng.uniform(-0.08, 0.08), rng.uniform(-0.01, 0.01))
        assert math.hypot(*j.tau) <= T * j.sigma * (1 + 1e-12) + 1e-15
        assert j.sigma >= 0.0


def test_square_path_at_constant_normal_load():
    """Sides of 1 mm: after each corner tau turns to the new side within a
    fraction of a mm (the lag decays like exp(-G_gamma0 s / |tau|)); |tau|
    never decreases (every increment loads along tau), stays below the CNL
    asymptote and the cone; sigma is held; the joint dilates on every side."""
    j = ij.Joint3D(P, sigma=1.0)
    sides = [(1, 0), (0, 1), (-1, 0), (0, -1)] * 2
    n, side = 100, 1.0
    prev_t, prev_u = 0.0, 0.0
    for d in sides:
        for _ in range(n):
            j.step_cns(d[0] * side / n, d[1] * side / n)
            t = math.hypot(*j.tau)
            assert t >= prev_t - 1e-12 and t <= T * j.sigma
            prev_t = t
        assert j.sigma == pytest.approx(1.0, abs=1e-12)
        lag = math.degrees(math.acos(max(-1.0, min(1.0, (j.tau1 * d[0] + j.tau2 * d[1]) / t))))
        assert lag < 0.1  # turned onto the side's direction
        assert j.u < prev_u  # dilation (u < 0) grows on every side
        prev_u = j.u
    assert j.gamma1 == pytest.approx(0.0, abs=1e-12) and j.gamma2 == pytest.approx(0.0, abs=1e-12)
    # the CNL asymptote of the 2D relation bounds |tau|
    r = ij.drive(P, [ij.CNL(gamma=20.0)], start=ij.Joint(P, sigma=1.0), points=20)
    assert prev_t <= r.tau[-1] * (1 + 1e-7)


def test_circular_path_at_constant_normal_load():
    """Radius R = 1 mm: tau settles at a constant magnitude lagging the slip
    direction (the tangent) by psi with sin(psi) = |tau| / (G_gamma0 R), the
    balance of the turning rate G_gamma0 sin(psi) / |tau| and the path's 1/R."""
    R, n, loops = 1.0, 720, 3
    j = ij.Joint3D(P, sigma=1.0)
    x0 = (R, 0.0)
    mags, lags = [], []
    for k in range(loops * n):
        a0, a1 = 2 * math.pi * k / n, 2 * math.pi * (k + 1) / n
        dg1 = R * (math.cos(a1) - math.cos(a0))
        dg2 = R * (math.sin(a1) - math.sin(a0))
        j.step_cns(dg1, dg2)
        t = math.hypot(*j.tau)
        tangent = (-math.sin(a1), math.cos(a1))
        cross = tangent[0] * j.tau2 - tangent[1] * j.tau1  # tau behind the tangent: < 0
        mags.append(t)
        lags.append(math.asin(max(-1.0, min(1.0, -cross / t))) if t > 0 else 0.0)
        assert t <= T * j.sigma * (1 + 1e-12)
    assert j.sigma == pytest.approx(1.0, abs=1e-12)
    t_last = mags[-1]
    assert abs(mags[-1] - mags[-n // 4]) <= 1e-3 * t_last  # steady magnitude over the last quarter
    expected = math.asin(t_last / (P.G_gamma0 * R))
    assert lags[-1] == pytest.approx(expected, abs=2e-3)
    assert math.degrees(expected) == pytest.approx(7.1, abs=0.2)
    del x0


def test_open_joint_and_errors():
    j = ij.Joint3D(P, sigma=0.5)
    j.step(0.01, 0.0, -1.0)  # pull apart: opens, no stress
    assert j.is_open and j.tau == (0.0, 0.0) and j.sigma == 0.0
    with pytest.raises(ValueError):
        ij.Joint3D(P, tau=(1.0, 0.0), sigma=1.0)  # outside the cone
    with pytest.raises(ValueError):
        j.step(float("nan"), 0.0, 0.0)
