"""The finite-increment integrator: closed forms, opening, step splitting,
rate independence, mirror symmetry, unit invariance, admissible domain."""
import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

import infilljoint as ij

P = ij.Parameters()
T, TC = P.tan_phi, P.tan_phi_c
N0 = P.N_u0
RATIO = P.normal_unload_ratio


def closed_form(u, N=N0):
    """sigma(u) = (2 N u / (3 sigma_ref^(1/3)))^(3/2) from the virgin state."""
    return (2.0 * N * u / (3.0 * P.sigma_ref ** (1 / 3))) ** 1.5


U_GRID = np.linspace(0.01, 0.58, 58)


# --- CTD: the closed form -------------------------------------------------

def test_ctd_paper_values():
    # the note's values, to the digits given
    for u, want, digits in [(0.07, 0.90, 2), (0.21, 4.69, 2), (0.35, 10.08, 2), (0.58, 21.5, 1)]:
        j = ij.Joint(P)
        j.step(0.0, u, 1e-8)
        assert round(j.sigma, digits) == want, (u, j.sigma)
        assert j.tau == 0.0


@pytest.mark.parametrize("tol", [1e-6, 1e-8, 1e-10])
def test_ctd_loading_closed_form_single_steps(tol):
    worst = 0.0
    for u in U_GRID:
        j = ij.Joint(P)
        j.step(0.0, u, tol)
        worst = max(worst, abs(j.sigma / closed_form(u) - 1))
    print(f"CTD loading, one step from virgin, tol={tol:g}: max rel err {worst:.2e}")
    assert worst <= 1e-9


def test_ctd_loading_closed_form_many_steps():
    j = ij.Joint(P)
    worst, u = 0.0, 0.0
    # irregular increments, first one from the virgin apex
    rng = np.random.default_rng(3)
    while u < 0.58:
        du = min(rng.uniform(1e-5, 0.02), 0.58 - u)
        j.step(0.0, du, 1e-8)
        u += du
        if u >= 0.01:
            worst = max(worst, abs(j.sigma / closed_form(j.u) - 1))
    print(f"CTD loading, many steps: max rel err {worst:.2e}")
    assert worst <= 1e-9
    assert j.u == pytest.approx(0.58, abs=1e-15)


def test_ctd_unloading_closed_form_2_7N():
    """Unloading from u_max: s = sigma^(2/3) decreases linearly at
    (2/3) 2.7 N_u0 / sigma_ref^(1/3) per unit u."""
    umax = 0.58
    j = ij.Joint(P)
    j.step(0.0, umax, 1e-10)
    s0 = j.sigma ** (2 / 3)
    k = 2.0 * RATIO * N0 / (3.0 * P.sigma_ref ** (1 / 3))
    u_zero = umax - s0 / k  # where sigma reaches 0 again
    worst_single = worst_many = 0.0
    for u in np.linspace(umax - 0.01, u_zero + 0.01, 40):
        want = (s0 - k * (umax - u)) ** 1.5
        a = ij.Joint(P, sigma=j.sigma, u=j.u)
        a.step(0.0, u - umax, 1e-10)
        worst_single = max(worst_single, abs(a.sigma / want - 1))
    b = ij.Joint(P, sigma=j.sigma, u=j.u)
    for u in np.linspace(umax, u_zero + 0.005, 60)[1:]:
        b.step(0.0, u - b.u, 1e-8)
        want = (s0 - k * (umax - b.u)) ** 1.5
        worst_many = max(worst_many, abs(b.sigma / want - 1))
    print(f"CTD unloading: max rel err one step {worst_single:.2e}, many steps {worst_many:.2e}")
    assert worst_single <= 1e-9 and worst_many <= 1e-9
    # and not the loading stiffness: 2.7 N is clearly different
    c = ij.Joint(P, sigma=j.sigma, u=j.u)
    c.step(0.0, -0.05, 1e-10)
    assert c.sigma == pytest.approx((s0 - k * 0.05) ** 1.5, rel=1e-9)
    assert abs(c.sigma - (s0 - k / RATIO * 0.05) ** 1.5) > 1.0


def test_ctd_reload_after_unload_follows_loading_form():
    # reload from an unloaded state at sigma1: s grows at (2/3) N_u0 again
    j = ij.Joint(P, sigma=5.0)
    j.step(0.0, 0.1, 1e-10)
    s1 = 5.0 ** (2 / 3) + 2 * N0 / 3 * 0.1
    assert j.sigma == pytest.approx(s1 ** 1.5, rel=1e-9)


# --- opening and re-engagement -----------------------------------------

def test_opening_and_reclosing():
    j = ij.Joint(P)
    j.step(0.0, 0.35, 1e-10)
    s0 = j.sigma ** (2 / 3)
    k = 2.0 * RATIO * N0 / 3.0
    u_zero = 0.35 - s0 / k
    j.step(0.0, -0.3, 1e-10)  # past sigma = 0
    assert j.sigma == 0.0 and j.tau == 0.0 and j.is_open
    assert j.opening == pytest.approx(u_zero - 0.05, rel=1e-9)
    assert j.u == pytest.approx(0.05, abs=1e-15)
    # more extension (and shear) while open: no stress
    j.step(0.2, -0.01, 1e-10)
    assert j.sigma == 0.0 and j.tau == 0.0 and j.gamma == pytest.approx(0.2)
    # close part of the way: still open
    j.step(0.0, 0.02, 1e-10)
    assert j.is_open and j.sigma == 0.0
    # close to exactly the opening point: engaged at zero stress
    j.step(0.0, u_zero - j.u, 1e-10)
    assert j.sigma == 0.0 and j.opening == pytest.approx(0.0, abs=1e-15)
    # then the virgin closed form, measured from the re-engagement point
    for du in (0.01, 0.1, 0.2):
        a = ij.Joint(P, sigma=j.sigma, u=j.u, opening=j.opening)
        a.step(0.0, du, 1e-10)
        assert a.sigma == pytest.approx(closed_form(du), rel=1e-9), du
    # one step straight through the opening into contact
    b = ij.Joint(P)
    b.step(0.0, 0.35, 1e-10)
    b.step(0.0, -0.3, 1e-10)
    b.step(0.0, (u_zero - b.u) + 0.07, 1e-10)
    assert b.sigma == pytest.approx(closed_form(0.07), rel=1e-9)
    assert not b.is_open


# --- step splitting -----------------------------------------------------

@st.composite
def state_and_increment(draw):
    sigma = draw(st.sampled_from([0.0, 1e-4, 1e-2]) | st.floats(0.0, 30.0))
    frac = draw(st.sampled_from([0.0, 1.0, -1.0, TC / T, -TC / T]) | st.floats(-1.0, 1.0))
    ang = draw(st.floats(0.0, 2 * math.pi))
    mag = 10 ** draw(st.floats(-4.0, 0.0))
    squash = draw(st.sampled_from([1.0, 0.2, 0.02]))  # du is usually smaller than dgamma
    return frac * T * sigma, sigma, mag * math.cos(ang), mag * math.sin(ang) * squash


# Stated bound: |one - pieces| <= 10 tol (sigma_ref + |tau| + |sigma|) for the
# stresses (one stress scale for both: the relation depends on x = tau/sigma,
# so tau inherits sigma's error; a CND step to sigma = 36 with tau = 0.01 is
# judged on 36, not on 0.01) and 10 tol (1 + |value|) for u and gamma.
# The integrator controls the error per substep: with big increments (up to
# |d| = 1 mm here, ~100 substeps at tol = 1e-10) the global error is a few tol.
SPLIT_MULTIPLE = 10.0
_split_worst = [0.0]


def _discrepancy(a, b, tol):
    stress = P.sigma_ref + abs(a.tau) + abs(a.sigma)
    d = max(abs(a.tau - b.tau), abs(a.sigma - b.sigma)) / stress
    for name in ("u", "gamma"):
        va, vb = getattr(a, name), getattr(b, name)
        d = max(d, abs(va - vb) / (1.0 + abs(va)))
    return d / tol


# Regression examples: states where the core failed before its fixes.
@example((6.8112014050098154e-06, 0.0010359773211812133, -4.987070779009647e-06, 6.351926388891045e-09))
@example((5.54309051452769e-05, 0.0001, 0.1, 0.0))
@example((5.54309051452769e-05, 0.0001, -0.001167917279577621, -0.0005027780354901726))
@settings(max_examples=150, deadline=None)
@given(state_and_increment())
def test_step_splitting(case):
    tau, sigma, dg, du = case
    # ill-conditioned, documented below (test_unstable_x0_at_low_stress)
    assume(not (0 < abs(tau) < 1e-6 and sigma < 0.15 and du > 0))
    tol = 1e-8
    one = ij.Joint(P, tau=tau, sigma=sigma)
    one.step(dg, du, tol)
    pieces = ij.Joint(P, tau=tau, sigma=sigma)
    for _ in range(1000):
        pieces.step(dg / 1000, du / 1000, tol)
    d = _discrepancy(one, pieces, tol)
    _split_worst[0] = max(_split_worst[0], d)
    # error per substep control: see test_step_splitting_slow
    assert d <= max(SPLIT_MULTIPLE, 2.0 * one.last_stats["substeps"]), (case, one, pieces)
    # the opening is a length: the integrator's length scale is sigma_ref / N_u0
    lscale = P.sigma_ref / P.N_u0
    assert abs(one.opening - pieces.opening) <= SPLIT_MULTIPLE * tol * (lscale + one.opening)


@pytest.mark.parametrize("case", [
    (0.0, 0.0, 0.40356157448850655, 0.1283414066079428),   # shear + closure from the apex
    (0.0, 0.01, 0.03162277660168379, 0.0),                 # CND through tan(phi_c) at low stress
    (0.0, 0.0, 0.31622776542781783, 3.8602022194885003e-07),
])
def test_single_step_converges_to_pieces(case):
    """At tight tol one step and 1000 pieces agree to a few tol (regression:
    these converged to a biased value, or needed 100x tol, before the fixes)."""
    tau, sigma, dg, du = case
    tol = 1e-11
    one = ij.Joint(P, tau=tau, sigma=sigma)
    one.step(dg, du, tol)
    pieces = ij.Joint(P, tau=tau, sigma=sigma)
    for _ in range(1000):
        pieces.step(dg / 1000, du / 1000, tol)
    assert _discrepancy(one, pieces, tol) <= SPLIT_MULTIPLE


def test_unstable_x0_at_low_stress():
    """x = 0 is unstable under compression at low stress: d(x)/du ~
    (G_u^+ f'(0) - N_u^+) x / sigma with G_u_max_plus f'(0) = 3.7 / (tan(phi)
    (1 - 1/e)) = 10.6 > 20 (sigma/sigma_ref)^(1/3) for sigma < 0.147 MPa. From
    sigma = 1e-4 to 1e-3 a tiny tau grows by exp(18.3): the relation itself
    amplifies any perturbation 1e8-fold (pieces of 1/1000 resolve it)."""
    tau0, du = 1e-12, 5.9e-4
    pieces = ij.Joint(P, tau=tau0, sigma=1e-4)
    for _ in range(1000):
        pieces.step(0.0, du / 1000, 1e-10)
    s0 = (1e-4) ** (2 / 3)
    k = 2 * N0 / 3
    growth = 3.7 / (T * (1 - math.exp(-1))) * 2 / k * (s0 ** -0.5 - (s0 + k * du) ** -0.5)
    assert growth == pytest.approx(18.3, abs=0.05)
    assert 1e7 < pieces.tau / tau0 < math.exp(growth)


@pytest.mark.xfail(strict=True, reason="ill-conditioned: one step at tol 1e-8 controls tau to the absolute "
                   "floor tol sigma_ref, far above tau = 1e-12, so it misses the exp(18) growth")
def test_step_splitting_unstable_case():
    one = ij.Joint(P, tau=1e-12, sigma=1e-4)
    one.step(0.0, 5.9e-4, 1e-8)
    pieces = ij.Joint(P, tau=1e-12, sigma=1e-4)
    for _ in range(1000):
        pieces.step(0.0, 5.9e-4 / 1000, 1e-8)
    assert _discrepancy(one, pieces, 1e-8) <= SPLIT_MULTIPLE


def test_step_splitting_report():
    print(f"step splitting: max discrepancy {_split_worst[0]:.3f} tol (bound {SPLIT_MULTIPLE})")


@settings(max_examples=100, deadline=None)
@given(state_and_increment(), st.floats(0.01, 0.99))
def test_two_pieces_any_split(case, frac):
    """Rate independence of the finite step: the result depends on the
    straight path only, not on where it is cut."""
    tau, sigma, dg, du = case
    tol = 1e-9
    one = ij.Joint(P, tau=tau, sigma=sigma)
    one.step(dg, du, tol)
    two = ij.Joint(P, tau=tau, sigma=sigma)
    two.step(frac * dg, frac * du, tol)
    two.step((1 - frac) * dg, (1 - frac) * du, tol)
    assert _discrepancy(one, two, tol) <= SPLIT_MULTIPLE


@settings(max_examples=200, deadline=None)
@given(st.floats(0.01, 30.0), st.floats(-0.999, 0.999), st.floats(0, 2 * math.pi))
def test_small_step_tends_to_eq13(sigma, frac, ang):
    """Joint.step(eps d)/eps -> increment(d): eq. 13 is the rate of step.
    States within eps of a switch (tau = 0 with unloading shear, x = tan
    phi_c) are excluded: there the step crosses it, as it should."""
    assume(frac == 0.0 or abs(frac) > 1e-3)
    assume(abs(abs(frac) * T - TC) > 1e-3)
    tau = frac * T * sigma
    dg, du = math.cos(ang), math.sin(ang)
    eps = 1e-7 * sigma
    j = ij.Joint(P, tau=tau, sigma=sigma)
    j.step(eps * dg, eps * du, 1e-12)
    rate = np.array([(j.tau - tau) / eps, (j.sigma - sigma) / eps])
    want = np.array(ij.increment(P, tau, sigma, dg, du))
    np.testing.assert_allclose(rate, want, rtol=0, atol=1e-4 * (1 + np.abs(want).max()))


# --- mirror symmetry and unit invariance ----------------------------------

def random_sequence(rng, n):
    seq = []
    for _ in range(n):
        kind = rng.integers(4)
        mag = 10 ** rng.uniform(-5, -0.5)
        ang = rng.uniform(0, 2 * math.pi)
        dg, du = mag * math.cos(ang), 0.1 * mag * math.sin(ang)
        if kind == 0:
            du = abs(du)  # compressive, to keep the path away from opening
        seq.append((dg, du))
    return seq


@pytest.mark.parametrize("seed", range(6))
def test_mirror_symmetry_of_step_sequences(seed):
    rng = np.random.default_rng(seed)
    s0 = rng.uniform(0.0, 10.0)
    x0 = rng.uniform(-1, 1) * T
    a = ij.Joint(P, tau=x0 * s0, sigma=s0)
    b = ij.Joint(P, tau=-x0 * s0, sigma=s0)
    worst = 0.0
    for dg, du in random_sequence(rng, 300):
        a.step(dg, du, 1e-9)
        b.step(-dg, du, 1e-9)
        # exact mirror: the integrator only sees the oriented frame
        assert b.tau == pytest.approx(-a.tau, rel=1e-12, abs=1e-14)
        assert b.sigma == pytest.approx(a.sigma, rel=1e-12, abs=1e-14)
        assert b.u == a.u and b.gamma == -a.gamma
        worst = max(worst, abs(a.tau + b.tau), abs(a.sigma - b.sigma))
    print(f"mirror seed {seed}: max |tau + tau_m|, |sigma - sigma_m| = {worst:.1e}")


@pytest.mark.parametrize("seed", range(4))
def test_unit_invariance(seed):
    """Parameters.si(): the same response in Pa and m, to ~tol."""
    rng = np.random.default_rng(100 + seed)
    q = P.si()
    s0 = rng.uniform(0.5, 10.0)
    x0 = rng.uniform(-1, 1) * T
    a = ij.Joint(P, tau=x0 * s0, sigma=s0)
    b = ij.Joint(q, tau=x0 * s0 * 1e6, sigma=s0 * 1e6)
    tol = 1e-9
    worst = 0.0
    for dg, du in random_sequence(rng, 200):
        a.step(dg, du, tol)
        b.step(dg * 1e-3, du * 1e-3, tol)
        for name, k in (("tau", 1e6), ("sigma", 1e6), ("u", 1e-3), ("gamma", 1e-3)):
            va, vb = getattr(a, name), getattr(b, name) / k
            worst = max(worst, abs(va - vb) / (1 + abs(va)))
    print(f"unit invariance seed {seed}: max rel diff {worst:.1e} (tol {tol:g})")
    assert worst <= 10 * tol
    # scaled(a, b) with arbitrary factors too
    r = P.scaled(7.0, 0.3)
    c = ij.Joint(r, sigma=7.0 * 2.0)
    d = ij.Joint(P, sigma=2.0)
    c.step(0.3 * 0.4, 0.3 * 0.01, tol)
    d.step(0.4, 0.01, tol)
    assert c.tau / 7.0 == pytest.approx(d.tau, rel=10 * tol)
    assert c.sigma / 7.0 == pytest.approx(d.sigma, rel=10 * tol)


# --- the admissible domain ------------------------------------------------

def check_admissible(j):
    assert math.isfinite(j.tau) and math.isfinite(j.sigma) and math.isfinite(j.u) and math.isfinite(j.gamma)
    assert j.sigma >= 0.0
    assert abs(j.tau) <= j.sigma * T * (1 + 1e-12)
    assert j.opening >= 0.0
    if j.opening > 0:
        assert j.sigma == 0.0 and j.tau == 0.0 and j.is_open
    if j.sliding:
        assert abs(j.tau) == pytest.approx(j.sigma * T, rel=1e-12) and j.sigma > 0


_domain_counts = {"steps": 0, "sliding": 0, "open": 0, "apex": 0, "near_zero": 0}


@pytest.mark.xdist_group("domain_counts")  # test_domain_counts_report reads their counts: one worker
@pytest.mark.parametrize("seed", range(8))
def test_domain_on_long_random_paths(seed):
    rng = np.random.default_rng(seed)
    j = ij.Joint(P, sigma=rng.uniform(0, 5))
    k_unload = 2.0 * RATIO * N0 / 3.0  # ds/du on CTD unloading (x = 0)
    for _ in range(1500):
        r = rng.uniform()
        if j.is_open and r < 0.5:  # close: exactly to the apex, or into contact
            dg, du = rng.choice([0.0, rng.uniform(-0.1, 0.1)]), j.opening * rng.choice([1.0, 1.0 + 1e-9, 1.5, 3.0])
        elif r < 0.25:  # big shear either way, with some normal change
            dg, du = rng.uniform(-2, 2), rng.uniform(-0.02, 0.05)
        elif r < 0.45:  # tiny increments
            dg, du = rng.uniform(-1e-6, 1e-6), rng.uniform(-1e-7, 1e-7)
        elif r < 0.55:  # normal only: loading/unloading
            dg, du = 0.0, rng.uniform(-0.05, 0.1)
        elif r < 0.62:  # unload to just above sigma = 0 (rough: x is not 0)
            dg, du = 0.0, -(j.sigma ** (2 / 3) / k_unload) * rng.uniform(0.9, 1.0)
        elif r < 0.8:  # forward shear while unloading: on the line, downwards
            dg, du = math.copysign(rng.uniform(0.01, 0.5), j.tau or 1.0), rng.uniform(-0.05, 0.0)
        else:  # anything at any scale
            mag = 10 ** rng.uniform(-8, 0.5)
            ang = rng.uniform(0, 2 * math.pi)
            dg, du = mag * math.cos(ang), 0.2 * mag * math.sin(ang)
        before = (j.tau, j.sigma, j.u, j.gamma)
        j.step(dg, du, 10 ** rng.uniform(-10, -4))
        assert j.u == pytest.approx(before[2] + du, abs=1e-12)
        assert j.gamma == pytest.approx(before[3] + dg, abs=1e-12)
        check_admissible(j)
        _domain_counts["steps"] += 1
        _domain_counts["sliding"] += j.sliding
        _domain_counts["open"] += j.is_open
        _domain_counts["apex"] += (j.sigma == 0.0 and not j.is_open)
        _domain_counts["near_zero"] += (0 < j.sigma < 1e-2)


@pytest.mark.xdist_group("domain_counts")
def test_domain_counts_report():
    print("domain checks:", _domain_counts)
    assert _domain_counts["steps"] == 8 * 1500
    # the paths visit every region: on the line, open, the apex, near sigma = 0
    assert _domain_counts["sliding"] > 500 and _domain_counts["open"] > 200
    assert _domain_counts["apex"] > 20 and _domain_counts["near_zero"] > 20


def test_follows_line_during_normal_unloading():
    """On the line, normal unloading with forward shear keeps the state on
    the line all the way down (section 3.3); no overshoot outside."""
    j = ij.Joint(P, tau=T * 10.0, sigma=10.0)
    for _ in range(100):
        j.step(0.01, -0.002, 1e-9)
        check_admissible(j)
        assert abs(j.tau) == pytest.approx(T * j.sigma, rel=1e-12)
        assert j.sliding
    assert j.sigma < 10.0
    # pure normal unloading from the line: G_u^- f drops tau along the line
    k = ij.Joint(P, tau=T * 10.0, sigma=10.0)
    k.step(0.0, -0.05, 1e-10)
    check_admissible(k)
    assert k.sigma < 10.0
    assert abs(k.tau) == pytest.approx(T * k.sigma, rel=1e-9)


def test_sliding_flag_on_forward_shear_on_line():
    j = ij.Joint(P, tau=T * 5.0, sigma=5.0)
    j.step(0.5, 0.0, 1e-9)
    assert j.sliding and j.tau == pytest.approx(T * 5.0, rel=1e-12) and j.sigma == pytest.approx(5.0, rel=1e-12)
    # Shear reversal on the line. With Table 2, eq. 13 gives dtau = G_gamma0
    # dgamma and dsigma = 3.5 N_gamma_dil dgamma: 3.8 < 11.9 tan(phi), the
    # raw increment points outside, so the joint slides down the line.
    j.step(-0.01, 0.0, 1e-9)
    assert j.sliding and j.tau == pytest.approx(T * j.sigma, rel=1e-12) and j.sigma < 5.0
    # With 3.5 -> 1 (3.8 > 3.4 tan(phi)) the reversal leaves the line inward.
    q = ij.Parameters(dilatancy_unload_ratio=1.0)
    k = ij.Joint(q, tau=T * 5.0, sigma=5.0)
    k.step(-0.01, 0.0, 1e-9)
    assert not k.sliding and abs(k.tau) < T * k.sigma * (1 - 1e-3)
    assert k.tau == pytest.approx(T * 5.0 - 3.8 * 0.01, rel=1e-9)
    assert k.sigma == pytest.approx(5.0 - 3.4 * 0.01, rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("tol", [1e-6, 1e-8, 1e-10])
@settings(max_examples=800, deadline=None)
@given(case=state_and_increment())
def test_step_splitting_slow(case, tol):
    tau, sigma, dg, du = case
    assume(not (0 < abs(tau) < 1e-6 and sigma < 0.15 and du > 0))
    one = ij.Joint(P, tau=tau, sigma=sigma)
    one.step(dg, du, tol)
    pieces = ij.Joint(P, tau=tau, sigma=sigma)
    for _ in range(1000):
        pieces.step(dg / 1000, du / 1000, tol)
    d = _discrepancy(one, pieces, tol)
    # error per substep control: the global error of the single step grows
    # with its number of substeps; stated bound max(10, 2 substeps) tol
    n = one.last_stats["substeps"]
    assert d <= max(SPLIT_MULTIPLE, 2.0 * n), (case, one, pieces, n)
    _slow_worst[tol] = max(_slow_worst.get(tol, (0, 0)), (d, n))


_slow_worst = {}


@pytest.mark.slow
def test_step_splitting_slow_report():
    print("slow step splitting, worst (discrepancy/tol, substeps) per tol:", _slow_worst)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(8, 40))
def test_domain_on_long_random_paths_slow(seed):
    test_domain_on_long_random_paths(seed)


def random_parameters(rng):
    kw = dict(phi_deg=rng.uniform(15, 45))
    kw["phi_c_deg"] = float(rng.choice([0.0, rng.uniform(0, kw["phi_deg"] - 1)]))
    for k in ("N_gamma0", "N_gamma_dil", "G_gamma0", "G_gammaf", "N_u0", "N_uf", "G_u_max_plus", "G_u_max_minus"):
        kw[k] = 10 ** rng.uniform(-0.5, 1.5)
    kw["dilatancy_unload_ratio"] = 10 ** rng.uniform(-0.5, 0.7)
    kw["normal_unload_ratio"] = 10 ** rng.uniform(0, 0.7)
    return ij.Parameters(**kw)


_random_param_counts = {"steps": 0, "budget_failures": 0}


@pytest.mark.parametrize("seed", range(12))
def test_domain_with_random_parameters(seed):
    """Any valid parameter set (phi_c = 0 included): every step either ends
    admissible or fails with RuntimeError and leaves the state unchanged.
    (Before the fix of ev_leave_line, 17 of 400 such paths left the line.)"""
    rng = np.random.default_rng(1000 + seed)
    p = random_parameters(rng)
    t = p.tan_phi
    j = ij.Joint(p, sigma=rng.uniform(0, 5))
    for _ in range(150):
        if j.is_open and rng.uniform() < 0.5:
            dg, du = rng.uniform(-0.1, 0.1), j.opening * rng.choice([1.0, 2.0])
        else:
            mag = 10 ** rng.uniform(-6, 0)
            ang = rng.uniform(0, 2 * math.pi)
            dg, du = mag * math.cos(ang), 0.2 * mag * math.sin(ang)
        before = (j.tau, j.sigma, j.u, j.gamma, j.opening)
        _random_param_counts["steps"] += 1
        try:
            j.step(dg, du, 1e-8)
        except RuntimeError:
            _random_param_counts["budget_failures"] += 1
            assert (j.tau, j.sigma, j.u, j.gamma, j.opening) == before
            continue
        assert j.sigma >= 0 and abs(j.tau) <= j.sigma * t * (1 + 1e-12) and math.isfinite(j.tau)


def test_domain_with_random_parameters_report():
    print("random parameter sets:", _random_param_counts)


def test_grazing_line_chatter_ends_within_the_work_bound():
    """Grazing of the Mohr-Coulomb line at small sigma (interior flow tangent
    to it) makes the integrator chatter line <-> interior. It used to spend
    the whole substep budget (~7 s) and refuse the step; the work bound now
    ends it with the tolerance warning, the state advanced and within the
    domain (docs/stability.md)."""
    p = ij.Parameters(phi_deg=31.383814504181178, phi_c_deg=0.0, N_gamma0=10.454266456611476,
                      N_gamma_dil=1.0348517470158334, G_gamma0=4.651615894683048, G_gammaf=0.7001301811310564,
                      N_u0=1.741696937697553, N_uf=13.989622688199054, G_u_max_plus=0.48097188307613264,
                      G_u_max_minus=4.653470819651073, dilatancy_unload_ratio=0.3247863154993404,
                      normal_unload_ratio=2.977298683797842)
    j = ij.Joint(p, tau=0.0011390151962505594, sigma=0.0019772351784682033)
    with pytest.warns(RuntimeWarning, match="tolerance not met within the work bound"):
        j.step(-0.12057981153583289, -0.027846782287875023, 1e-8)
    assert j.gamma == -0.12057981153583289 and j.u == -0.027846782287875023  # the whole increment taken
    assert j.sigma >= 0.0 and abs(j.tau) <= j.sigma * p.tan_phi * (1 + 1e-12)
