"""Hostile input through the Python bindings: status arrays, the state checks
of zero increments, finite tangents, the work bound's status, pickling and
the keyword checks (the C ABI side: tests/cpp/test_hostile.cpp)."""
import copy
import math
import pickle

import numpy as np
import pytest

import infilljoint as ij
from infilljoint import _core

P = ij.Parameters()
T = P.tan_phi


def arrays(n, tau=0.0, sigma=1.0):
    return [np.full(n, tau), np.full(n, sigma), np.zeros(n), np.zeros(n)]


def test_step3d_batch_with_line_dilatancy_is_refused_not_skipped():
    # was: nothing stepped and an uninitialised status array (0 on fresh memory) returned
    p = ij.Parameters(line_dilatancy=0.3)
    n = 4
    t1, t2, s, u, g1, g2 = (np.full(n, 0.1), np.zeros(n), np.ones(n), np.zeros(n), np.zeros(n), np.zeros(n))
    d = np.full(n, 1e-3)
    with pytest.raises(ValueError, match="line_dilatancy"):
        _core.step3d_batch(p, t1, t2, s, u, g1, g2, d, d, np.zeros(n))
    assert np.all(t1 == 0.1)


BAD_STATES = [  # (tau, sigma, u, opening): ij_step refuses each, with dgamma = du = 0 too
    (math.nan, 1.0, 0.0, 0.0), (0.0, -1.0, 0.0, 0.0), (10.0, 5.0, 0.0, 0.0), (0.0, 1.0, math.nan, 0.0),
    (0.1, 1.0, 0.0, 0.5), (0.0, 0.0, 0.0, -1.0), (0.0, math.inf, 0.0, 0.0)]


@pytest.mark.parametrize("state", BAD_STATES)
def test_batch_zero_increment_checks_the_state(state):
    tau, sigma, u, opening = state
    a = [np.array([tau]), np.array([sigma]), np.array([u]), np.zeros(1)]
    z = np.zeros(1)
    st = _core.step_batch(P, *a, z, z, opening=np.array([opening]))
    assert st[0] < 0  # was 0
    with pytest.raises(ValueError):
        ij.Joint(P, tau=tau, sigma=sigma, u=u, opening=opening)
    st3 = _core.step3d_batch(P, np.array([tau]), np.zeros(1), np.array([sigma]), np.array([u]), np.zeros(1),
                             np.zeros(1), z, z, z, opening=np.array([opening]))
    assert st3[0] == st[0]


def test_batch_equals_batch_of_one_bit_for_bit():
    """Every contact of a batch as if alone (chunking, zero increments, the line, sigma = 0)."""
    rng = np.random.default_rng(5)
    n = 300
    sigma = np.where(rng.random(n) < 0.1, 0.0, 10.0 ** rng.uniform(-12, 2, n))
    x = np.where(rng.random(n) < 0.2, np.sign(rng.random(n) - 0.5), rng.uniform(-1, 1, n))
    tau = x * T * sigma
    dg = np.where(rng.random(n) < 0.2, 0.0, rng.normal(0, 1, n) * 10.0 ** rng.uniform(-8, 0, n))
    du = np.where(rng.random(n) < 0.2, 0.0, rng.normal(0, 1, n) * 10.0 ** rng.uniform(-8, 0, n))
    for p in (P, ij.Parameters(dphi_deg=3.0)):
        a = [tau.copy(), sigma.copy(), np.zeros(n), np.zeros(n)]
        op = np.zeros(n)
        st = _core.step_batch(p, *a, dg, du, opening=op)
        for i in range(n):
            b = [tau[i:i + 1].copy(), sigma[i:i + 1].copy(), np.zeros(1), np.zeros(1)]
            ob = np.zeros(1)
            sb = _core.step_batch(p, *b, dg[i:i + 1], du[i:i + 1], opening=ob)
            assert sb[0] == st[i]
            for k in range(4):
                assert b[k][0] == a[k][i] or (math.isnan(b[k][0]) and math.isnan(a[k][i]))
            assert ob[0] == op[i]


@pytest.mark.parametrize("p", [P, ij.Parameters(line_dilatancy=0.3)], ids=["paper", "line_dilatancy"])
def test_batch_with_slides_refuses_a_bad_slide_as_one_contact(p):
    """The slide array (the structure-of-arrays path): a NaN, infinite or
    negative slide is refused with its code and the contact kept, zero
    increments too, as in a batch of one (the kernel, which does not read the
    slide, stepped such contacts)."""
    rng = np.random.default_rng(8)
    n = 300  # two chunks, the second without a bad slide
    sigma = 10.0 ** rng.uniform(-3, 1, n)
    tau = rng.uniform(-0.9, 0.9, n) * T * sigma
    slide = np.where(rng.random(n) < 0.5, 0.0, rng.random(n))
    bad = (np.arange(n) < 256) & (rng.random(n) < 0.15)
    slide[bad] = np.array([math.nan, math.inf, -1.0])[np.arange(n)[bad] % 3]
    dg = np.where(rng.random(n) < 0.2, 0.0, rng.normal(0, 1, n) * 10.0 ** rng.uniform(-6, -2, n))
    du = np.where(rng.random(n) < 0.2, 0.0, rng.normal(0, 1, n) * 10.0 ** rng.uniform(-6, -2, n))
    a = [tau.copy(), sigma.copy(), np.zeros(n), np.zeros(n)]
    sl = slide.copy()
    st = _core.step_batch(p, *a, dg, du, opening=np.zeros(n), slide=sl)
    assert bad.sum() > 20
    assert np.all(st[bad] == np.where(np.isnan(slide[bad]) | np.isinf(slide[bad]),
                                      _core.status_codes["IJ_E_NONFINITE"], _core.status_codes["IJ_E_STATE"]))
    assert np.all(a[0][bad] == tau[bad]) and np.all(a[1][bad] == sigma[bad])
    for i in range(n):
        b = [tau[i:i + 1].copy(), sigma[i:i + 1].copy(), np.zeros(1), np.zeros(1)]
        sb1 = slide[i:i + 1].copy()
        sb = _core.step_batch(p, *b, dg[i:i + 1], du[i:i + 1], opening=np.zeros(1), slide=sb1)
        assert sb[0] == st[i]
        for k in range(4):
            assert b[k][0] == a[k][i]
        assert sb1[0] == sl[i] or (math.isnan(sb1[0]) and math.isnan(sl[i]))


# Steps this small may end with IJ_W_TOLERANCE (state advanced, within the domain: a RuntimeWarning);
# the check here is the tangent's finiteness, so that one warning is let through, any other fails.
@pytest.mark.filterwarnings("ignore:.*tolerance not met within the work bound:RuntimeWarning")
@pytest.mark.parametrize("d", [(5e-324, 0.0), (0.0, 5e-324), (1e-200, -3e-201), (-1e-110, 1e-110)])
def test_tangent_finite_for_tiny_increments(d):
    # was: all NaN with a success status (|d|^-3 overflowed)
    j = ij.Joint(P, tau=0.0, sigma=5.0)
    D = j.step(d[0], d[1], tangent=True)
    assert np.all(np.isfinite(D))
    j3 = ij.Joint3D(P, tau=(0.0, 0.0), sigma=5.0)
    D3 = j3.step(d[0], 0.0, d[1], tangent=True)
    assert np.all(np.isfinite(D3))


def test_tangent_finite_with_every_extension():
    p = ij.Parameters(dphi_deg=4.0, G_gamma0_exponent=0.4, G_gammaf_exponent=0.4, line_dilatancy=0.3,
                      dilatancy_below_line=0.5)
    j = ij.Joint(p, tau=0.072861, sigma=0.119195)
    D = j.step(-0.0012011, -0.0097428, tol=7.9e-6, tangent=True)
    assert np.all(np.isfinite(D))


def test_status_list_has_the_warning():
    assert _core.status_codes["IJ_W_TOLERANCE"] == 1
    assert "tolerance not met" in _core.status_message(1)
    assert all(c < 0 for name, c in _core.status_codes.items() if name.startswith("IJ_E_"))


def test_tolerance_bounds():
    j = ij.Joint(P, tau=0.1, sigma=1.0)
    with pytest.raises(ValueError, match="1e-14"):
        j.step(0.01, 0.0, tol=1e-15)
    assert (j.tau, j.gamma) == (0.1, 0.0)
    j.step(0.01, 0.0, tol=1e-14)  # the bound itself is admissible
    assert j.gamma == 0.01


def test_parameters_setter_refuses_bool():
    p = ij.Parameters()
    with pytest.raises(TypeError, match="phi_deg"):
        p.phi_deg = True
    assert p.phi_deg == 29.0
    p.phi_deg = 30  # an int is a number
    assert p.phi_deg == 30.0


def test_parameter_upper_bounds():
    with pytest.raises(ValueError, match="N_gamma_dil"):
        ij.Parameters(N_gamma_dil=1.7976931348623157e308)
    with pytest.raises(ValueError, match="sigma_ref"):
        ij.Parameters(sigma_ref=5e-324)
    ij.Parameters().si()  # SI units stay admissible


@pytest.mark.parametrize("slide", [math.nan, math.inf, -1.0])
def test_joint_refuses_bad_slide(slide):
    with pytest.raises(ValueError):
        ij.Joint(P, tau=0.1, sigma=1.0, slide=slide)
    with pytest.raises(ValueError):
        ij.Joint3D(P, tau=(0.1, 0.0), sigma=1.0, slide=slide)


def test_joint3d_takes_opening_and_slide():
    p = ij.Parameters(line_dilatancy=0.3)
    j = ij.Joint3D(p, tau=(0.1, 0.05), sigma=1.0, slide=0.25)
    assert j.slide == 0.25
    o = ij.Joint3D(p, opening=0.01)
    assert o.opening == 0.01
    o.step(0.0, 0.0, 0.02)  # closes the opening first, then loads
    assert o.opening == 0.0 and o.sigma > 0.0
    with pytest.raises(ValueError):
        ij.Joint3D(p, tau=(0.1, 0.0), sigma=1.0, opening=0.01)  # open with stress


def test_step_cns_names_the_stiffness():
    j = ij.Joint3D(P, tau=(0.1, 0.0), sigma=1.0)
    with pytest.raises(ValueError, match="stiffness"):
        j.step_cns(1e-3, 0.0, stiffness=-1.0)


@pytest.mark.parametrize("how", ["pickle", "copy", "deepcopy"])
def test_joints_pickle_and_copy(how):
    p = ij.Parameters(line_dilatancy=0.3, phi_deg=31.0)
    j = ij.Joint(p, tau=0.2, sigma=1.0)
    j.step(0.5, 0.0)
    j3 = ij.Joint3D(p, tau=(0.2, 0.1), sigma=1.0)
    j3.step(0.3, 0.2, 0.0)
    dup = {"pickle": lambda o: pickle.loads(pickle.dumps(o)), "copy": copy.copy, "deepcopy": copy.deepcopy}[how]
    for a in (j, j3):
        b = dup(a)
        for f in ("tau", "sigma", "u", "gamma", "opening", "slide", "sliding", "is_open"):
            assert getattr(a, f) == getattr(b, f), f
        assert b.parameters.to_dict() == a.parameters.to_dict()
    k = dup(j)
    k.step(0.1, 0.0)
    assert k.gamma != j.gamma  # independent


def test_setstate_checks_the_state():
    j = ij.Joint(P, tau=0.2, sigma=1.0)
    state = list(j.__getstate__())
    state[1] = 10.0  # |tau| far outside the line
    with pytest.raises(ValueError):
        ij.Joint.__new__(ij.Joint).__setstate__(tuple(state))
