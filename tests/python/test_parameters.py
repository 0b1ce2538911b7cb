"""Parameters: Table 2 defaults, the paper's constants, validation naming the
field, unit scaling."""
import math
import pickle

import pytest

import infilljoint as ij

TABLE2 = dict(N_gamma0=2.4, N_gamma_dil=3.4, G_gamma0=3.8, G_gammaf=1.2, N_u0=20.0, N_uf=8.0,
              sigma_ref=1.0, G_u_max_plus=3.7, G_u_max_minus=17.5, phi_deg=29.0, phi_c_deg=12.0)
CONSTANTS = dict(dilatancy_unload_ratio=3.5, normal_unload_ratio=2.7, stiffness_decay_base=20.0,
                 normal_exponent=1.0 / 3.0)
# the extensions beyond the paper, off by default (docs/theory.md)
EXTENSIONS_OFF = dict(dphi_deg=0.0, G_gamma0_exponent=0.0, G_gammaf_exponent=0.0, line_dilatancy=0.0,
                      dilatancy_slide=1.0, stress_dilatancy=1.0, dilatancy_below_line=0.0, reversal_contraction=0.0,
                      reversal_stiffness_ratio=1.0)


def test_defaults_are_table2_and_paper_constants():
    p = ij.Parameters()
    for k, v in {**TABLE2, **CONSTANTS, **EXTENSIONS_OFF}.items():
        assert getattr(p, k) == v, k
    assert set(ij.Parameters.names) == set(TABLE2) | set(CONSTANTS) | set(EXTENSIONS_OFF)
    assert p.tan_phi == pytest.approx(math.tan(math.radians(29.0)), rel=1e-15)
    assert p.tan_phi_c == pytest.approx(math.tan(math.radians(12.0)), rel=1e-15)


def test_keyword_override_and_dict_and_pickle():
    p = ij.Parameters(phi_deg=30.0, N_u0=25.0)
    assert p.phi_deg == 30.0 and p.N_u0 == 25.0 and p.G_gamma0 == 3.8
    d = p.to_dict()
    assert d["phi_deg"] == 30.0 and len(d) == 24
    q = pickle.loads(pickle.dumps(p))
    assert q.to_dict() == d


BAD = [
    ("N_gamma0", float("nan")), ("G_gamma0", float("inf")), ("N_u0", -1.0), ("N_uf", 0.0),
    ("sigma_ref", 0.0), ("sigma_ref", -2.0), ("G_u_max_minus", -17.5), ("G_gammaf", float("-inf")),
    ("phi_deg", 0.0), ("phi_deg", 90.0), ("phi_deg", 120.0), ("phi_c_deg", -1.0),
    ("phi_c_deg", 29.0), ("phi_c_deg", 35.0), ("stiffness_decay_base", 1.0),
    ("normal_exponent", 1.0), ("normal_exponent", 0.0), ("normal_unload_ratio", -2.7),
]


@pytest.mark.parametrize("field,value", BAD)
def test_invalid_value_raises_value_error_naming_field(field, value):
    with pytest.raises(ValueError, match=field):
        ij.Parameters(**{field: value})


@pytest.mark.parametrize("field,value", BAD)
def test_invalid_assignment_keeps_previous_value(field, value):
    p = ij.Parameters()
    before = p.to_dict()
    with pytest.raises(ValueError, match=field):
        setattr(p, field, value)
    assert p.to_dict() == before


def test_phi_below_phi_c_names_phi_c():
    # lowering phi under phi_c makes the set invalid: the message names phi_c
    with pytest.raises(ValueError, match="phi_c_deg"):
        ij.Parameters(phi_deg=10.0)


def test_unknown_keyword_is_type_error_naming_it():
    with pytest.raises(TypeError, match="N_gamma_0"):
        ij.Parameters(N_gamma_0=2.4)


def test_scaled_and_si():
    p = ij.Parameters()
    q = p.si()
    r = p.scaled(1e6, 1e-3)
    assert q.to_dict() == r.to_dict()
    k = 1e6 / 1e-3
    for name in ("N_gamma0", "N_gamma_dil", "G_gamma0", "G_gammaf", "N_u0", "N_uf", "G_u_max_plus",
                 "G_u_max_minus"):
        assert getattr(q, name) == pytest.approx(getattr(p, name) * k, rel=1e-15)
    assert q.sigma_ref == 1e6
    for name in ("phi_deg", "phi_c_deg", *CONSTANTS):
        assert getattr(q, name) == getattr(p, name)
