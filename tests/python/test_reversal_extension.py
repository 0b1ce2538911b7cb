"""The reversal extension `reversal_contraction` (c_r, docs/reference/shear-reversal.md):
a step back in the contractant zone (tau/sigma < tan phi_c) contracts,
N_gamma^- = -N_gamma0 + c_r (N_gamma0 + r N_gamma_dil), instead of the paper's
-N_gamma0 (which dilates the joint). Reference values written out from
that formula and eq. 13, not from the solver; the C ABI test
(tests/c/test_c_abi.c, test_reversal_contraction) checks the same numbers."""
from __future__ import annotations

import math

import numpy as np
import pytest

import infilljoint as ij

C_R = 0.6
N_MINUS = -2.4 + C_R * (2.4 + 3.5 * 3.4)  # 6.18 MPa/mm with Table 2


def _eq13(Pp, Pm, dgamma, du):
    """(dtau, dsigma) of eq. 13 for the moduli matrices P+ and P- (rows tau, sigma)."""
    d = np.array([dgamma, du])
    n = math.hypot(dgamma, du)
    return 0.5 * (Pp + Pm) @ d + (Pp - Pm) @ (d * d) / (2.0 * n)


def test_off_by_default_and_bounded():
    assert ij.Parameters().reversal_contraction == 0.0
    row = ij.paramtable.TABLE["reversal_contraction"]
    assert row["unit"] == "-" and row["default"] == 0.0
    with pytest.raises(ValueError, match="reversal_contraction"):
        ij.Parameters(reversal_contraction=1.5)


def test_step_back_below_phi_c_contracts():
    """Table 2, tau/sigma = 0.1 < tan 12 deg: a CND step back unloads tau at
    G_gamma0 and drops sigma at N_gamma^- = 6.18 MPa/mm (the paper: sigma
    rises at N_gamma0 = 2.4, the joint dilates); every forward step (eq.
    13's blend of P- included) and every step in the dilatant zone are the
    paper's, bit for bit."""
    P0, P = ij.Parameters(), ij.Parameters(reversal_contraction=C_R)
    assert N_MINUS == pytest.approx(6.18, abs=1e-12)
    dtau, dsig = ij.increment(P, 0.5, 5.0, -0.01, 0.0)
    assert dtau == pytest.approx(-0.038, rel=1e-13) and dsig == pytest.approx(-N_MINUS * 0.01, rel=1e-13)
    assert ij.increment(P0, 0.5, 5.0, -0.01, 0.0)[1] == pytest.approx(+0.024, rel=1e-13)
    Pp, Pm = ij.moduli(P, 0.5, 5.0)
    assert Pp[1, 0] == -2.4 and Pm[1, 0] == pytest.approx(N_MINUS, rel=1e-14)
    for tau, dg, du in [(0.5, 0.01, 0.0), (0.5, 0.01, -0.002), (1.5, -0.01, 0.0), (1.5, -0.01, 0.003)]:
        assert tuple(ij.increment(P, tau, 5.0, dg, du)) == tuple(ij.increment(P0, tau, 5.0, dg, du))
    # a step back with du != 0: eq. 13 with the extension's N_gamma^- in P-
    dg, du = -0.01, 0.002
    w_minus = 0.5 * (dg - dg * dg / math.hypot(dg, du))
    diff = ij.increment(P, 0.5, 5.0, dg, du)[1] - ij.increment(P0, 0.5, 5.0, dg, du)[1]
    assert diff == pytest.approx((N_MINUS + 2.4) * w_minus, rel=1e-9)
    # the mirror: tau < 0 sheared back with dgamma > 0
    dtau_m, dsig_m = ij.increment(P, -0.5, 5.0, 0.01, 0.0)
    assert (dtau_m, dsig_m) == (pytest.approx(-dtau, rel=1e-15), pytest.approx(dsig, rel=1e-15))


def test_cnd_back_leg_is_linear_in_the_contractant_zone():
    """On CND (du = 0) eq. 13 is the gamma column alone and both moduli are
    constant below tan phi_c: 0.1 mm back from (0.5, 5) MPa ends at
    tau = 0.5 - 3.8 x 0.1, sigma = 5 - 6.18 x 0.1 (same numbers as the C ABI test)."""
    P = ij.Parameters(reversal_contraction=C_R)
    j = ij.Joint(P, tau=0.5, sigma=5.0)
    j.step(-0.1, 0.0, tol=1e-10)
    assert j.tau == pytest.approx(0.12, abs=1e-9) and j.sigma == pytest.approx(5.0 - 0.618, abs=1e-9)


def test_cnl_step_back_closes_at_the_rate_of_eq13():
    """CNL at 5 MPa to 0.15 mm (tau/sigma 0.11, below tan phi_c) and back: the
    paper opens the joint (it undoes the virgin contraction), the extension
    closes it; the path's first closure rate and tau's fall are eq. 13's
    with the moduli at the state and du chosen to hold sigma."""
    P0, P = ij.Parameters(), ij.Parameters(reversal_contraction=1.0)
    rates = {}
    for name, p in (("paper", P0), ("extension", P)):
        top = ij.drive(p, [ij.CTD(sigma=5.0), ij.CNL(gamma=0.15)]).final
        back = ij.drive(p, [ij.CNL(gamma=0.05)], start=top, points=100)
        assert top.tau / top.sigma < p.tan_phi_c and np.all(back.tau > 0)
        Pp, Pm = ij.moduli(p, top.tau, top.sigma)
        lo, hi = -1.0, 1.0                                      # du per mm back: dsigma(du) = 0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _eq13(Pp, Pm, -1.0, mid)[1] < 0 else (lo, mid)
        du = 0.5 * (lo + hi)
        path_du = (back.u[1] - back.u[0]) / (back.gamma[0] - back.gamma[1])
        path_dtau = (back.tau[1] - back.tau[0]) / (back.gamma[0] - back.gamma[1])
        assert path_du == pytest.approx(du, rel=5e-3, abs=1e-5)
        assert path_dtau == pytest.approx(_eq13(Pp, Pm, -1.0, du)[0], rel=1e-2)
        rates[name] = (du, back.final.u - top.u)
    assert rates["paper"][0] < 0 and rates["paper"][1] < 0          # the paper opens
    assert rates["extension"][0] > 0.1 and rates["extension"][1] > 0.01  # the extension closes


def test_3d_reversal_along_one_axis_is_2d():
    P = ij.Parameters(reversal_contraction=0.8)
    a = ij.Joint(P, tau=0.4, sigma=3.0)
    b = ij.Joint3D(P, tau=(0.4, 0.0), sigma=3.0)
    for dg, du in [(-0.05, 0.0), (-0.05, 0.002), (-0.1, -0.001), (0.07, 0.0)]:
        a.step(dg, du, tol=1e-9)
        b.step(dg, 0.0, du, tol=1e-9)
        assert (b.tau1, b.tau2, b.sigma, b.u) == (a.tau, 0.0, a.sigma, a.u)


def test_calibration_recovers_it_from_a_cnd_reversal():
    """A CND reversal (Table 2 with c_r = 0.7: 0 -> 0.5 -> 0 mm from 5 MPa; the
    step back crosses tan phi_c and tau = 0) split at its turn by
    `reversal_parts` gives back c_r and the paper's constant
    dilatancy_unload_ratio (3.5), which only a step back reads."""
    made = ij.Parameters(reversal_contraction=0.7)
    r = ij.drive(made, [ij.CTD(sigma=5.0), ij.CND(gamma=0.5), ij.CND(gamma=0.0)], points=20)
    parts = ij.calibration.reversal_parts(np.column_stack([r.gamma, r.u, r.tau, r.sigma])[20:])
    assert [(q.gamma[0], q.gamma[-1]) for q in parts] == [(0.0, 0.5), (0.5, 0.0)]
    back = parts[1]
    assert back.tau[0] / back.sigma[0] > made.tan_phi_c and back.tau[-1] < 0   # crosses both
    fit = ij.calibrate(cnd=parts, free=["reversal_contraction", "dilatancy_unload_ratio"],
                       start={"reversal_contraction": 0.3}, guess=False)
    assert fit.success and sorted(fit.determined) == ["dilatancy_unload_ratio", "reversal_contraction"]
    assert fit.parameters.reversal_contraction == pytest.approx(0.7, rel=1e-4)
    assert fit.parameters.dilatancy_unload_ratio == pytest.approx(3.5, rel=1e-4)
    # without the turn the forward part alone cannot see either
    with pytest.raises(ValueError, match="determine none"):
        ij.calibrate(cnd=parts[:1], free=["reversal_contraction", "dilatancy_unload_ratio"],
                     start={"reversal_contraction": 0.3}, guess=False)


def test_reversal_parts_refuses_a_bad_part():
    a = np.array([[0.0, 0.0, 0.0, 5.0], [0.1, 0.0, 0.3, 5.1], [0.2, 0.0, np.nan, 5.2], [0.1, 0.0, 0.2, 5.0]])
    with pytest.raises(ValueError, match="non-finite"):
        ij.calibration.reversal_parts(a, name="leg")
