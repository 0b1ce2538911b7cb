"""The extensions beyond the paper through the Python face: the compiled
relation against an independent solve_ivp integration of the extended
equations (reference_ext.py), parameters by name, the slide state in Joint,
Joint3D, drive and step_batch, and the default being the paper's relation."""
import numpy as np
import pytest

import infilljoint as ij
import reference_ext as RX

EXT = dict(N_gamma0=2.8, N_gamma_dil=3.0, G_gamma0=4.2, G_gammaf=1.0, N_u0=22.0, N_uf=7.0,
           G_u_max_plus=4.5, G_u_max_minus=6.0, phi_deg=31.0, phi_c_deg=11.0, dphi_deg=3.0,
           G_gamma0_exponent=0.3, G_gammaf_exponent=0.15, line_dilatancy=0.3, dilatancy_slide=1.5,
           stress_dilatancy=0.5)


@pytest.mark.parametrize("b", [0.0, 0.6, 1.0])
@pytest.mark.parametrize("sigma0, K", [(1.0, 0.0), (5.0, 0.0), (5.0, 5.0), (20.0, 0.0)])
def test_shear_matches_independent_integration(sigma0, K, b):
    """b: the dilatancy below the line (dilatancy_below_line)."""
    p = ij.Parameters(**EXT, dilatancy_below_line=b)
    ref, g_line = RX.shear(p, 0.0, sigma0, 5.0, K, rtol=1e-12)  # at 1e-11 the [5-5-1] slide was off by 1.5e-7
    j = ij.Joint(p, sigma=sigma0)
    leg = ij.CNL(gamma=5.0) if K == 0 else ij.CNS(gamma=5.0, stiffness=K)
    r = ij.drive(p, leg, start=j, tol=1e-11, points=5)
    f = r.final
    if sigma0 > 1.0:  # at 1 MPa the shear levels off below the line (the paper's low-stress plateau)
        assert g_line is not None and f.slide > 0.5  # the path reached the line and slid on it
    assert f.slide == pytest.approx(ref[3], abs=1e-7)
    assert f.tau == pytest.approx(ref[0], rel=1e-7, abs=1e-9)
    assert f.sigma == pytest.approx(ref[1], rel=1e-7, abs=1e-9)
    assert f.u - r.u[0] == pytest.approx(ref[2], rel=1e-6, abs=1e-9)


def test_dilatancy_below_line():
    """Under CNL the plastic dilatancy below the line adds b (x - tan phi(sigma))/beta
    to -du/dgamma and leaves tau and sigma as they are (eq. 13 sees du_e,
    which the CNL condition fixes); under CND it raises sigma. Without the
    line dilatancy x never exceeds tan phi(sigma): no effect at all."""
    p0, p1 = ij.Parameters(**EXT), ij.Parameters(**EXT, dilatancy_below_line=1.0)
    j0, j1 = ij.Joint(p0, sigma=20.0), ij.Joint(p1, sigma=20.0)
    t_cs = np.tan(np.radians(EXT["phi_deg"] - EXT["dphi_deg"] * np.log10(21.0)))
    extra = []
    for _ in range(30):  # 20 MPa: below the line up to gamma 3.59 (reference)
        x = j1.tau / j1.sigma
        a = ij.drive(p0, ij.CNL(gamma=j0.gamma + 0.1), start=j0, tol=1e-10, points=1).final
        b = ij.drive(p1, ij.CNL(gamma=j1.gamma + 0.1), start=j1, tol=1e-10, points=1).final
        assert b.tau == pytest.approx(a.tau, rel=1e-9) and b.sigma == pytest.approx(20.0, rel=1e-12)
        extra.append(((j1.u - b.u) - (j0.u - a.u)) / 0.1)  # the rates' difference: D
        h0, h1 = x - t_cs, b.tau / b.sigma - t_cs
        # the step's mean of the hinge max(x - t_cs, 0), x linear over the step (to O(dx^2))
        mean = 0.5 * (max(h0, 0.0) + max(h1, 0.0)) if h0 * h1 >= 0 else max(h0, h1) ** 2 / (2 * abs(h1 - h0))
        assert extra[-1] == pytest.approx(mean / EXT["stress_dilatancy"], abs=1e-3)
        j0, j1 = a, b
    assert extra[-1] > 0.1 and extra[0] == 0.0  # the rule acted, and not from x = 0
    a = ij.drive(p0, ij.CND(gamma=3.0), start=ij.Joint(p0, sigma=20.0), points=3).final
    c = ij.drive(p1, ij.CND(gamma=3.0), start=ij.Joint(p1, sigma=20.0), points=3).final
    assert c.sigma > a.sigma * 1.01
    q0 = ij.Parameters(**dict(EXT, line_dilatancy=0.0))
    q1 = ij.Parameters(**dict(EXT, line_dilatancy=0.0, dilatancy_below_line=1.0))
    for leg in (ij.CNL(gamma=5.0), ij.CND(gamma=5.0), ij.CNS(gamma=5.0, stiffness=5.0)):
        r0 = ij.drive(q0, leg, start=ij.Joint(q0, sigma=5.0), points=20)
        r1 = ij.drive(q1, leg, start=ij.Joint(q1, sigma=5.0), points=20)
        assert np.array_equal(r0.u, r1.u) and np.array_equal(r0.sigma, r1.sigma)


def test_peak_and_softening_under_cnl():
    p = ij.Parameters(**EXT)
    r = ij.drive(p, ij.CNL(gamma=6.0), start=ij.Joint(p, sigma=5.0), points=120)
    k = int(np.argmax(r.tau))
    assert 0 < k < len(r.tau) - 10 and r.tau[k] / r.tau[-1] > 1.05
    # after the peak: tau on the softening line, still dilating
    x_end = r.tau[-1] / r.sigma[-1]
    assert x_end == pytest.approx(ij.friction_line(p, 5.0, r.final.slide), rel=1e-9)
    assert np.all(np.diff(r.u[k:]) < 0)


def test_defaults_are_the_paper():
    p = ij.Parameters()
    assert ij.friction_line(p, 7.0) == p.tan_phi
    r = ij.drive(p, ij.CNL(gamma=5.0), start=ij.Joint(p, sigma=1.0), points=10)
    assert r.final.slide == 0.0
    q = ij.Parameters(dilatancy_slide=3.0, stress_dilatancy=0.2)  # inert without line_dilatancy
    s = ij.drive(q, ij.CNL(gamma=5.0), start=ij.Joint(q, sigma=1.0), points=10)
    assert np.array_equal(r.tau, s.tau) and np.array_equal(r.u, s.u)


def test_names_bounds_and_scaling():
    p = ij.Parameters(line_dilatancy=0.3, dilatancy_slide=2.0)
    assert p.si().dilatancy_slide == pytest.approx(2e-3) and p.si().line_dilatancy == 0.3
    for name, bad in (("dphi_deg", -1.0), ("G_gamma0_exponent", 1.0), ("line_dilatancy", 3.0),
                      ("dilatancy_slide", 0.0), ("stress_dilatancy", -1.0), ("dilatancy_below_line", 1.5)):
        with pytest.raises(ValueError, match=name):
            ij.Parameters(**{name: bad})
    with pytest.raises(ValueError, match="stress_dilatancy"):
        ij.Parameters(dilatancy_below_line=0.5, stress_dilatancy=0.0)
    # SI and MPa/mm give the same response
    pm = ij.Parameters(**EXT)
    ps = pm.si()
    a = ij.drive(pm, ij.CNL(gamma=3.0), start=ij.Joint(pm, sigma=2.0), points=5)
    b = ij.drive(ps, ij.CNL(gamma=3e-3), start=ij.Joint(ps, sigma=2e6), points=5)
    assert np.allclose(b.tau, 1e6 * a.tau, rtol=1e-6) and np.allclose(b.u, 1e-3 * a.u, rtol=1e-6, atol=1e-12)


def test_slide_state_in_joint3d_and_batch():
    p = ij.Parameters(**EXT)
    j = ij.Joint(p, sigma=1.0)
    j3 = ij.Joint3D(p, sigma=1.0)
    for _ in range(40):
        j.step(0.1, -0.01)
        j3.step(0.0, 0.1, -0.01)  # along axis 2: the 2D relation exactly
    assert j.slide > 0 and j3.slide == j.slide and abs(j3.tau[1]) == abs(j.tau)
    n = 50
    tau, sigma, u, g, sl = np.zeros(n), np.ones(n), np.zeros(n), np.zeros(n), np.zeros(n)
    with pytest.raises(ValueError, match="slide"):
        ij.step_batch(p, tau, sigma, u, g, np.full(n, 0.1), np.zeros(n))
    for _ in range(40):
        st = ij.step_batch(p, tau, sigma, u, g, np.full(n, 0.1), np.full(n, -0.01), slide=sl)
        assert np.all(st == 0)
    assert np.all(sl == j.slide) and np.all(tau == j.tau)
