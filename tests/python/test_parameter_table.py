"""The core's parameter table (_core.parameter_table, parameters.hpp) is the
one source of names, units, defaults, ranges, SI factors and plugin indices,
and the calibration's boxes and start-value cap read it."""
import math

import pytest

import infilljoint as ij
from infilljoint import _core, export, paramtable
from infilljoint.calibration import _default_bounds, _param
from infilljoint.startvalues import PHI_CAP_DECADES

ROWS = _core.parameter_table()


def test_rows_follow_the_parameters_and_their_defaults():
    d = _core.Parameters().to_dict()
    si = _core.Parameters().si().to_dict()
    assert [r["name"] for r in ROWS] == list(_core.Parameters.names)
    for i, r in enumerate(ROWS):
        assert r["plugin_index"] == i + 1
        assert r["default"] == d[r["name"]]
        assert si[r["name"]] == pytest.approx(r["default"] * r["si_factor"], rel=1e-15)
        assert r["unit"] == export.unit_of(r["name"])
    by = paramtable.TABLE
    assert (by["N_u0"]["default"], by["N_u0"]["unit"], by["N_u0"]["si_unit"]) == (20.0, "stress/length", "Pa/m")
    assert by["phi_deg"]["si_factor"] == 1.0 and by["sigma_ref"]["si_factor"] == 1e6
    assert by["dilatancy_slide"]["si_factor"] == 1e-3


@pytest.mark.parametrize("row", ROWS, ids=[r["name"] for r in ROWS])
def test_each_finite_end_of_a_range_is_where_parameters_refuse(row):
    for end, is_open, step in (("lower", row["lower_open"], -1.0), ("upper", row["upper_open"], 1.0)):
        b = row[end]
        if math.isinf(b):
            continue
        bad = b if is_open else math.nextafter(b, step * math.inf)
        with pytest.raises(ValueError, match=row["name"]):
            _core.Parameters(**{row["name"]: bad})


def test_calibration_boxes_are_the_tables():
    assert _default_bounds("phi_deg", 29.0) == (5.0, 60.0)
    assert _default_bounds("stress_dilatancy", 1.0) == (0.05, 3.0)
    lo, hi = _default_bounds("N_u0", 20.0)
    assert lo == pytest.approx(20.0 / 30.0, rel=1e-15) and hi == pytest.approx(600.0, rel=1e-15)
    lo, hi = _default_bounds("sigma_ref", 1.0)
    assert (lo, hi) == (0.01, 100.0)
    for r in ROWS:  # every box lies inside the valid range
        if r["fit_span"] is None:
            assert r["lower"] <= r["fit_lower"] < r["fit_upper"] <= r["upper"]
        else:
            assert r["fit_lower"] is None and r["fit_span"] > 1.0


def test_phi_cap_is_the_cores():
    assert PHI_CAP_DECADES == _core.phi_cap_decades == math.log10(1.0 + _core.phi_sigma_cap)
    # a trial point at the cap's margin passes the core's coupled rule on dphi_deg
    p = _param(dict(_core.Parameters().to_dict(), dphi_deg=50.0))
    assert p.phi_deg - p.dphi_deg * PHI_CAP_DECADES > p.phi_c_deg
    with pytest.raises(ValueError, match="dphi_deg"):
        ij.Parameters(dphi_deg=(29.0 - 12.0) / PHI_CAP_DECADES)


def test_markdown_has_a_row_per_parameter():
    lines = paramtable.markdown().splitlines()
    assert len(lines) == len(ROWS) + 2
    assert lines[2 + 9].startswith("| 10 | `phi_deg` | deg | degrees | 29 | (0, 90) | 1 |")
