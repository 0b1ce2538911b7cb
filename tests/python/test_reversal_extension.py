"""The reversal extensions (docs/reference/shear-reversal.md).

`reversal_contraction` (c_r): a step back in the contractant zone (tau/sigma
< tan phi_c) contracts, N_gamma^- = -N_gamma0 + c_r (N_gamma0 + r
N_gamma_dil), instead of the paper's -N_gamma0 (which dilates the joint).
`reversal_stiffness_ratio` (rho): a step back unloads tau at G_gamma0 [rho +
(1 - rho) f(x)] instead of the paper's G_gamma0. Reference values written
out from those formulas and eq. 13, not from the solver; the C ABI test
(tests/c/test_c_abi.c, test_reversal_contraction, test_reversal_stiffness)
checks the same numbers."""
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


def _cnl_du_back(p, state) -> float:
    """du per mm of a step back that holds sigma (CNL) in eq. 13 with the moduli at `state`
    (bisection of dsigma(du) = 0)."""
    Pp, Pm = ij.moduli(p, state.tau, state.sigma)
    lo, hi = -1.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _eq13(Pp, Pm, -1.0, mid)[1] < 0 else (lo, mid)
    return 0.5 * (lo + hi)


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
        du = _cnl_du_back(p, top)
        path_du = (back.u[1] - back.u[0]) / (back.gamma[0] - back.gamma[1])
        path_dtau = (back.tau[1] - back.tau[0]) / (back.gamma[0] - back.gamma[1])
        assert path_du == pytest.approx(du, rel=5e-3, abs=1e-5)
        assert path_dtau == pytest.approx(_eq13(Pp, Pm, -1.0, du)[0], rel=1e-2)
        rates[name] = (du, back.final.u - top.u)
    assert rates["paper"][0] < 0 and rates["paper"][1] < 0          # the paper opens
    assert rates["extension"][0] > 0.1 and rates["extension"][1] > 0.01  # the extension closes


@pytest.mark.parametrize(("fields", "tau0", "back"), [
    ({"reversal_contraction": 0.8}, 0.4, -0.1),
    ({"reversal_stiffness_ratio": 0.3, "reversal_contraction": 0.5}, 1.2, -0.4),
])
def test_3d_reversal_along_one_axis_is_2d(fields, tau0, back):
    P = ij.Parameters(**fields)
    a = ij.Joint(P, tau=tau0, sigma=3.0)
    b = ij.Joint3D(P, tau=(tau0, 0.0), sigma=3.0)
    for dg, du in [(-0.05, 0.0), (-0.05, 0.002), (back, -0.001), (0.07, 0.0)]:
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


# ------------------------------------------------------ reversal_stiffness_ratio

RHO = 0.4
TAN_PHI = math.tan(math.radians(29.0))  # Table 2


def _f(x):
    """f(x) of eqs. 22-23: 0 at x = 0, 1 on the line x = tan(phi)."""
    return (1.0 - math.exp(-x / TAN_PHI)) / (1.0 - math.exp(-1.0))


def _G_back(x, rho=RHO):
    return 3.8 * (rho + (1.0 - rho) * _f(x))


def test_reversal_stiffness_off_by_default_and_bounded():
    assert ij.Parameters().reversal_stiffness_ratio == 1.0
    row = ij.paramtable.TABLE["reversal_stiffness_ratio"]
    assert row["unit"] == "-" and row["default"] == 1.0
    for bad in (0.0, -0.5, 10.5, float("nan")):
        with pytest.raises(ValueError, match="reversal_stiffness_ratio"):
            ij.Parameters(reversal_stiffness_ratio=bad)


def test_step_back_unloads_tau_at_G_back():
    """Table 2, rho = 0.4: a CND step back at tau/sigma = 0.1 unloads tau at
    3.8 (0.4 + 0.6 f(0.1)) = 2.1154 MPa/mm, at x = 0.4 faster, from the line
    at G_gamma0 itself; its normal column, and every forward step (eq. 13's
    blend of P- included), are the paper's bit for bit."""
    P0, P = ij.Parameters(), ij.Parameters(reversal_stiffness_ratio=RHO)
    assert _G_back(0.1) == pytest.approx(2.1154, abs=1e-4)
    for tau in (0.5, 2.0, 5.0 * P.tan_phi):
        dtau, dsig = ij.increment(P, tau, 5.0, -0.01, 0.0)
        assert dtau == pytest.approx(-_G_back(tau / 5.0) * 0.01, rel=1e-13)
        assert dsig == ij.increment(P0, tau, 5.0, -0.01, 0.0)[1]
        Pp, Pm = ij.moduli(P, tau, 5.0)
        assert Pm[0, 0] == pytest.approx(_G_back(tau / 5.0), rel=1e-14)
        # the mirror: tau < 0 sheared back with dgamma > 0
        assert ij.increment(P, -tau, 5.0, 0.01, 0.0)[0] == pytest.approx(-dtau, rel=1e-15)
    assert _G_back(P.tan_phi) == pytest.approx(3.8, rel=1e-15)
    for tau, dg, du in [(0.5, 0.01, 0.0), (0.5, 0.01, -0.002), (2.0, 0.01, 0.003), (2.0, 0.0, 0.002)]:
        assert tuple(ij.increment(P, tau, 5.0, dg, du)) == tuple(ij.increment(P0, tau, 5.0, dg, du))


def test_cnl_reversal_unloads_softer_as_tau_falls():
    """CNL at 5 MPa to 2 mm and 1 mm back: the forward leg is the paper's bit
    for bit; on the way back the extension's tau falls more slowly than the
    paper's once tau/sigma has dropped (rho < 1) and never faster, and the
    path's first rate back is eq. 13's with the step back's moduli and du
    chosen to hold sigma."""
    P0, P = ij.Parameters(), ij.Parameters(reversal_stiffness_ratio=RHO)
    legs = [ij.CTD(sigma=5.0), ij.CNL(gamma=2.0)]
    top, top0 = ij.drive(P, legs).final, ij.drive(P0, legs).final
    assert (top.tau, top.sigma, top.u) == (top0.tau, top0.sigma, top0.u)
    back = ij.drive(P, [ij.CNL(gamma=1.0)], start=top, points=100, tol=1e-9)
    back0 = ij.drive(P0, [ij.CNL(gamma=1.0)], start=top0, points=100, tol=1e-9)
    assert np.all(back.tau[1:] >= back0.tau[1:] - 1e-9)
    assert back.tau[-1] > back0.tau[-1] + 0.1
    Pp, Pm = ij.moduli(P, top.tau, top.sigma)
    du = _cnl_du_back(P, top)
    path_dtau = (back.tau[1] - back.tau[0]) / (back.gamma[0] - back.gamma[1])
    assert path_dtau == pytest.approx(_eq13(Pp, Pm, -1.0, du)[0], rel=2e-2)


def test_calibration_recovers_rho_from_a_cnd_reversal():
    """A CND reversal made with rho = 0.4 (0 -> 0.5 -> 0.1 mm from 5 MPa),
    split at its turn: rho comes back to 1e-4; the forward part alone
    cannot see it."""
    made = ij.Parameters(reversal_stiffness_ratio=RHO)
    r = ij.drive(made, [ij.CTD(sigma=5.0), ij.CND(gamma=0.5), ij.CND(gamma=0.1)], points=20)
    parts = ij.calibration.reversal_parts(np.column_stack([r.gamma, r.u, r.tau, r.sigma])[20:])
    fit = ij.calibrate(cnd=parts, free=["reversal_stiffness_ratio"], start={"reversal_stiffness_ratio": 0.8},
                       guess=False)
    assert fit.success and fit.determined == ["reversal_stiffness_ratio"]
    assert fit.parameters.reversal_stiffness_ratio == pytest.approx(RHO, rel=1e-4)
    with pytest.raises(ValueError, match="determine none"):
        ij.calibrate(cnd=parts[:1], free=["reversal_stiffness_ratio"], start={"reversal_stiffness_ratio": 0.8},
                     guess=False)


def test_stretches_chain_their_history_and_keep_the_spread():
    """`PathData.stretches`: NAME:k parts sharing the turning rows, each after
    the first continuing from the one before (its parent and the gamma of the
    turn), the seed spread cut with the rows; the figures label them by number."""
    from infilljoint.data import SeedSpread, load_path
    from infilljoint.figures import leg_label

    r = ij.drive(ij.Parameters(), [ij.CTD(sigma=5.0), ij.CND(gamma=0.5), ij.CND(gamma=0.1), ij.CND(gamma=0.4)],
                 points=20)
    leg = load_path(np.column_stack([r.gamma, r.u, r.tau, r.sigma])[20:], "CND", name="d/reversal_cnd_5.csv",
                    reversal=True)
    leg.spread = SeedSpread.of_std({"tau": np.arange(len(leg), dtype=float)}, {"tau": leg.tau}, "band")
    parts = leg.stretches()
    assert [q.name for q in parts] == [f"d/reversal_cnd_5.csv:{k}" for k in range(3)]
    assert [len(q) for q in parts] == [21, 21, 21] and all(not q.turns for q in parts)
    assert parts[0].parent is None
    for a, b in zip(parts[:-1], parts[1:]):
        assert b.parent[0] is a and b.parent[1] == a.gamma[-1] == b.gamma[0]
    assert parts[1].spread.std["tau"].tolist() == list(range(20, 41))
    assert leg_label(parts[2]).startswith("reversal_cnd_5 stretch 2: sigma0 ")   # its own first row's
    assert leg_label(leg).startswith("reversal_cnd_5: sigma0")
