"""Stability stress through the Python API: random paths with reversals
every step (increments 1e-12 to 10 mm, all directions), states near sigma = 0
and on the Mohr-Coulomb line, the explicit batch path against Joint.step, no
drift on the line, and cyclic CNL ratcheting equal to the relation's own.
The long versions (10^6 increments) are marked slow: pytest -m slow."""
import math

import numpy as np
import pytest

import infilljoint as ij

P = ij.Parameters()
T = math.tan(math.radians(P.phi_deg))
W_TOLERANCE = ij._core.status_codes["IJ_W_TOLERANCE"]  # done, tolerance not met within the work bound
TC = math.tan(math.radians(P.phi_c_deg))


def admissible(tau, sigma, u, gamma):
    tau, sigma = np.asarray(tau), np.asarray(sigma)
    assert np.all(np.isfinite(tau)) and np.all(np.isfinite(sigma))
    assert np.all(np.isfinite(u)) and np.all(np.isfinite(gamma))
    assert np.all(sigma >= 0.0)
    assert np.all(np.abs(tau) <= T * sigma * (1 + 1e-12))


def random_increments(rng, n):
    """Directions uniform, sizes log-uniform in [1e-12, 10] mm, reversed every step."""
    a = rng.uniform(0, 2 * np.pi, n)
    r = 10.0 ** rng.uniform(-12, 1, n)
    sign = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    return sign * r * np.cos(a), sign * r * np.sin(a)


def special_state(rng):
    k = rng.integers(0, 6)
    s = rng.uniform(0.1, 10.0)
    return [(0.0, 0.0), (0.5 * T * 1e-12, 1e-12), (T * s, s), (-T * s, s), (TC * s, s),
            (rng.uniform(-0.999, 0.999) * T * s, s)][k]


def test_random_path_joint_step():
    rng = np.random.default_rng(3)
    n = 3000
    dg, du = random_increments(rng, n)
    j = ij.Joint(P, sigma=1.0)
    for i in range(n):
        if i % 97 == 0 or j.sigma > 1e4:
            tau, sigma = special_state(rng)
            j = ij.Joint(P, tau=tau, sigma=sigma)
        j.step(dg[i], du[i], tol=1e-8)
        admissible(j.tau, j.sigma, j.u, j.gamma)


def batch_walk(contacts, steps, seed, compare_every=0):
    rng = np.random.default_rng(seed)
    sigma = 10.0 ** rng.uniform(-1, 1, contacts)
    tau = rng.uniform(-0.99, 0.99, contacts) * T * sigma
    u, gamma, opening = np.zeros(contacts), np.zeros(contacts), np.zeros(contacts)
    worst = 0.0
    warned = 0
    for k in range(steps):
        if k % 37 == 0:
            for c in rng.integers(0, contacts, max(1, contacts // 20)):
                tau[c], sigma[c] = special_state(rng)
                opening[c] = 0.0
        big = sigma > 1e4
        sigma[big], tau[big] = 1.0, 0.0
        dg, du = random_increments(rng, contacts)
        small = rng.uniform(size=contacts) < 0.8  # explicit-size most of the time
        dg[small] *= 1e-6
        du[small] *= 1e-6
        before = (tau.copy(), sigma.copy(), u.copy(), gamma.copy(), opening.copy())
        st = ij.step_batch(P, tau, sigma, u, gamma, dg, du, tol=1e-6, opening=opening)
        # only a documented refusal (substep budget, state kept) or the work bound's warning
        # (IJ_W_TOLERANCE: state advanced, within the domain, checked below) may occur
        assert np.all(np.isin(st, [0, W_TOLERANCE, -7]))
        warned += int(np.count_nonzero(st == W_TOLERANCE))
        failed = st < 0
        for a, b in zip((tau, sigma, u, gamma, opening), before):
            np.testing.assert_array_equal(a[failed], b[failed])
        admissible(tau, sigma, u, gamma)
        assert np.all(opening >= 0) and np.all(sigma[opening > 0] == 0) and np.all(tau[opening > 0] == 0)
        if compare_every:
            for c in range(0, contacts, compare_every):
                if st[c] != 0 or opening[c] > 0 or before[4][c] > 0:
                    continue
                # against the scalar step at the same tol: a fallback is that
                # step, the fast path is within its tolerance of it
                j = ij.Joint(P, tau=before[0][c], sigma=before[1][c])
                j.step(dg[c], du[c], tol=1e-6)
                worst = max(worst, abs(j.tau - tau[c]) / (1 + abs(j.tau)), abs(j.sigma - sigma[c]) / (1 + j.sigma))
    assert warned <= contacts * steps // 1000  # the work bound is for hostile increments: rare here
    return worst


def test_step_batch_random_walk():
    worst = batch_walk(400, 60, seed=5, compare_every=20)
    assert worst <= 1e-5  # tol 1e-6 per increment


def test_step_batch_explicit_size_matches_step():
    """Explicit-size increments take the fast path; its result is within the
    tolerance of the converged scalar step."""
    rng = np.random.default_rng(11)
    n = 2000
    sigma = 10.0 ** rng.uniform(-0.3, 1.3, n)
    tau = rng.uniform(-0.95, 0.95, n) * T * sigma
    a = rng.uniform(0, 2 * np.pi, n)
    r = 10.0 ** rng.uniform(-7, -5, n)
    dg, du = r * np.cos(a), r * np.sin(a)
    t2, s2, u2, g2 = tau.copy(), sigma.copy(), np.zeros(n), np.zeros(n)
    tol = 1e-6
    assert np.all(ij.step_batch(P, t2, s2, u2, g2, dg, du, tol=tol) == 0)
    for i in range(0, n, 10):
        j = ij.Joint(P, tau=tau[i], sigma=sigma[i])
        j.step(dg[i], du[i], tol=1e-12)
        assert abs(j.tau - t2[i]) <= 10 * tol * (1 + abs(j.tau))
        assert abs(j.sigma - s2[i]) <= 10 * tol * (1 + j.sigma)
        assert u2[i] == du[i] and g2[i] == dg[i]


@pytest.mark.parametrize("o", [1.0, -1.0])
def test_no_drift_on_the_line(o):
    """Forward shear at constant u on the line is perfectly plastic: the state
    must not move at all, however many steps."""
    j = ij.Joint(P, tau=o * T * 5.0, sigma=5.0)
    tau0, sigma0 = j.tau, j.sigma
    for _ in range(2000):
        j.step(o * 1e-3, 0.0, tol=1e-8)
    assert j.tau == tau0 and j.sigma == sigma0
    # and many contacts on the line through the batch path (scalar fallback)
    n = 100
    tau, sigma = np.full(n, o * T * 5.0), np.full(n, 5.0)
    u, gamma = np.zeros(n), np.zeros(n)
    for _ in range(200):
        ij.step_batch(P, tau, sigma, u, gamma, np.full(n, o * 1e-4), np.zeros(n), tol=1e-8)
    np.testing.assert_array_equal(tau, o * T * 5.0)
    np.testing.assert_array_equal(sigma, 5.0)


def frozen_cycle(tau, sigma, a):
    """Change of (u, tau) over one cycle +a, -a under CNL predicted with the
    moduli frozen at the state (first order in a)."""
    def du_for(t, dg):
        lo, hi = -10 * abs(dg), 10 * abs(dg)
        f = lambda x: ij.increment(P, t, sigma, dg, x)[1]  # noqa: E731
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            if (f(mid) > 0) == (f(hi) > 0):
                hi = mid
            else:
                lo = mid
        return 0.5 * (lo + hi)
    du1 = du_for(tau, a)
    dt1 = ij.increment(P, tau, sigma, a, du1)[0]
    du2 = du_for(tau + dt1, -a)
    dt2 = ij.increment(P, tau + dt1, sigma, -a, du2)[0]
    return du1 + du2, dt1 + dt2


@pytest.mark.parametrize("tau0", [0.5, 1.5])
def test_cyclic_cnl_ratchet_is_the_relations(tau0):
    """Small CNL cycles ratchet (loading and unloading moduli differ): u
    compacts and tau relaxes per cycle by the relation's own amount, however
    the cycles are cut into increments (no numerical ratcheting)."""
    a, cycles = 1e-4, 20
    legs = [leg for _ in range(cycles) for leg in (ij.CNL(gamma=a), ij.CNL(gamma=0.0))]
    ends = []
    for points in (1, 5):
        r = ij.drive(P, legs, start=ij.Joint(P, tau=tau0, sigma=5.0), tol=1e-10, points=points)
        ends.append(((r.u[-1] - r.u[0]) / cycles, (r.tau[-1] - r.tau[0]) / cycles))
        np.testing.assert_allclose(r.sigma, 5.0, rtol=1e-12)
    pu, pt = frozen_cycle(tau0, 5.0, a)
    assert pu > 0 and pt < 0  # compaction and relaxation of tau, the relation's prediction
    np.testing.assert_allclose(ends[0], (pu, pt), rtol=2e-2)
    np.testing.assert_allclose(ends[1], ends[0], rtol=1e-6)


@pytest.mark.slow
def test_step_batch_random_walk_long():
    """10^6 increments: 1000 contacts x 1000 steps."""
    batch_walk(1000, 1000, seed=17, compare_every=100)


@pytest.mark.slow
def test_random_path_joint_step_long():
    rng = np.random.default_rng(23)
    n = 200_000
    dg, du = random_increments(rng, n)
    j = ij.Joint(P, sigma=1.0)
    refused = 0
    for i in range(n):
        if i % 97 == 0 or j.sigma > 1e4:
            tau, sigma = special_state(rng)
            j = ij.Joint(P, tau=tau, sigma=sigma)
        before = (j.tau, j.sigma, j.u, j.gamma)
        try:
            j.step(dg[i], du[i], tol=1e-8)
        except RuntimeError as e:  # the documented refusal (substep budget); state unchanged
            assert "substep budget" in str(e)
            assert (j.tau, j.sigma, j.u, j.gamma) == before
            refused += 1
        if i % 100 == 0:
            admissible(j.tau, j.sigma, j.u, j.gamma)
    assert refused <= n // 10000
