"""`infilljoint dem check A --against B`: two data folders leg by leg with
the validation measure, on folders whose differences are known."""

from __future__ import annotations

import importlib
import json

import numpy as np
import pytest

from test_dem_smoke import dem  # noqa: F401  (imports infilljoint.dem without the core)

scatter = importlib.import_module("infilljoint.dem.scatter")
from infilljoint.dem import main as dem_main  # noqa: E402


def _folder(d, gamma, du=0.0, kind="CNL"):
    """One CNL leg u = 0.3 - 0.1 gamma + du, tau = 1 + 0.5 gamma (linear: the
    interpolation between the two samplings is exact), sigma = 5."""
    d.mkdir()
    A = np.column_stack([gamma, 0.3 - 0.1 * gamma + du, 1.0 + 0.5 * gamma, 0 * gamma + 5.0])
    np.savetxt(d / "cnl_sigma05.csv", A, delimiter=",", header="gamma_mm,u_mm,tau_MPa,sigma_MPa",
               comments="", fmt="%.12g")
    (d / "index.json").write_text(json.dumps([{"file": "cnl_sigma05.csv", "kind": kind,
                                               "sigma0_MPa": 5.0, "gamma0_mm": 0.0}]))
    return d


def test_an_offset_in_u_is_its_share_of_the_range(tmp_path):
    a = _folder(tmp_path / "a", np.linspace(0.0, 5.0, 501))
    # other rows, a shorter leg (to 4 mm) and u 0.02 mm lower
    b = _folder(tmp_path / "b", np.linspace(0.0, 4.0, 173), du=-0.02)
    rows = {r["quantity"]: r for r in scatter.leg_differences(a, b)}
    # A's rows within B's gamma range: 0..4 mm (401 rows, the first not counted)
    assert rows["u"]["rows"] == 401
    assert rows["u"]["nrms"] == pytest.approx(0.02 / 0.4, rel=1e-9)     # range of u on 0..4 mm
    assert rows["tau"]["nrms"] == pytest.approx(0.0, abs=1e-9)    # the CSV rounding (12 digits)


def test_a_leg_that_starts_elsewhere_is_read_from_the_first_folders_start(tmp_path):
    """A CTD unloading after a shear starts where the shear ended; the same curve
    0.02 mm further along (another run's start) is no difference in the measure."""
    for name, u0 in (("a", 0.30), ("b", 0.32)):
        d = tmp_path / name
        d.mkdir()
        u = np.linspace(u0, u0 - 0.2, 201)
        A = np.column_stack([0 * u + 2.0, u, 0 * u, 1.0 + 20.0 * (u - u0 + 0.2)])
        np.savetxt(d / "ctd_after_x_unload.csv", A, delimiter=",",
                   header="gamma_mm,u_mm,tau_MPa,sigma_MPa", comments="", fmt="%.12g")
        (d / "index.json").write_text(json.dumps([{"file": "ctd_after_x_unload.csv", "kind": "CTD",
                                                   "sigma0_MPa": 5.0, "gamma0_mm": 2.0}]))
    (row,) = scatter.leg_differences(tmp_path / "a", tmp_path / "b")
    assert row["quantity"] == "sigma" and row["rows"] == 201
    # at the same absolute u the two would differ by 20 x 0.02 = 0.4 MPa, 0.1 of the range
    assert row["nrms"] == pytest.approx(0.0, abs=1e-9)


def test_kind_mismatch_is_refused(tmp_path):
    a = _folder(tmp_path / "a", np.linspace(0.0, 5.0, 51))
    b = _folder(tmp_path / "b", np.linspace(0.0, 5.0, 51), kind="CND")
    with pytest.raises(ValueError, match="cnl_sigma05.csv: a CNL leg"):
        scatter.leg_differences(a, b)


def test_check_against_prints_the_worst(tmp_path, capsys):
    a = _folder(tmp_path / "a", np.linspace(0.0, 5.0, 51))
    b = _folder(tmp_path / "b", np.linspace(0.0, 5.0, 51), du=0.05)
    assert dem_main(["check", str(a), "--against", str(b)]) == 0
    out = capsys.readouterr().out
    assert "worst: 0.1000 (cnl_sigma05, u)" in out
    # the macro figures of a folder without a virgin CTD or metadata: nan, not met
    assert "virgin CTD sigma at u = 0.07 mm (MPa)                           1      nan" in out


def test_the_rate_check_noise_and_the_second_folder_on_its_range(tmp_path, capsys):
    a = _folder(tmp_path / "a", np.linspace(0.0, 5.0, 501))
    g = np.linspace(0.0, 2.0, 101)   # the half-rate repeat, to 2 mm, u 0.01 mm higher
    np.savetxt(a / "ratecheck_cnl_sigma05_halfrate.csv",
               np.column_stack([g, 0.31 - 0.1 * g, 1.0 + 0.5 * g, 0 * g + 5.0]), delimiter=",",
               header="gamma_mm,u_mm,tau_MPa,sigma_MPa", comments="", fmt="%.12g")
    b = _folder(tmp_path / "b", np.linspace(0.0, 5.0, 251), du=0.03)
    rc = scatter.rate_check_noise(a, b)
    assert rc["leg"] == "cnl_sigma05" and rc["gamma_max_mm"] == pytest.approx(2.0)
    # on 0..2 mm the range of u is 0.2 mm: 0.01 / 0.2 and 0.03 / 0.2 (B's whole leg: 0.03 / 0.5)
    assert rc["noise"]["u"] == pytest.approx(0.05, rel=1e-9)
    assert rc["b"]["u"] == pytest.approx(0.15, rel=1e-9)
    assert rc["noise"]["tau"] == pytest.approx(0.0, abs=1e-9)
    assert scatter.rate_check_noise(b) is None      # no rate check in B
    assert dem_main(["check", str(a), "--against", str(b)]) == 0
    out = capsys.readouterr().out
    assert "worst: 0.0600 (cnl_sigma05, u)" in out
    assert "(cnl_sigma05 at half rate against full rate, gamma <= 2.00 mm): tau 0.0000, u 0.0500" in out
    assert "cnl_sigma05 on the same range: tau 0.0000, u 0.1500" in out


def test_the_second_seed_differs_from_the_first_by_more_than_the_validation_goal():
    """data/dem_seed2 (data/dem_unfiltered's deck, seed 2, the validation legs): on the
    normal response the two samples differ by more than issue 11's goal for a
    relation's prediction (docs/calibration.md); tau and the virgin CTD agree
    far better."""
    from test_dem_smoke import ROOT

    rows = {(r["leg"], r["quantity"]): r["nrms"]
            for r in scatter.leg_differences(ROOT / "data" / "dem_unfiltered", ROOT / "data" / "dem_seed2")}
    assert len(rows) == 14
    assert rows[("cnl_sigma05", "u")] > 0.2 and rows[("cnl_sigma10", "u")] > 0.2
    assert rows[("cnl_sigma05", "tau")] < 0.1 and rows[("ctd_virgin_load", "sigma")] < 0.01


def _mpi_against_serial():
    from test_dem_smoke import ROOT

    data = ROOT / "data"
    return (scatter.rate_check_noise(data / "dem", data / "dem_mpi"),
            scatter.rate_check_noise(data / "dem", data / "dem_seed2_tuned"))


@pytest.mark.parametrize("q", ["tau", "u"])
def test_the_mpi_run_differs_from_the_serial_one_less_than_two_samples(q):
    """data/dem_mpi (data/dem's sample, loaded with --np 2) against data/dem on
    the 5 MPa CNL over the rate check's range: closer than two samples of the
    deck are (data/dem against data/dem_seed2_tuned, seed 2, the same measure)."""
    rc, seeds = _mpi_against_serial()
    assert rc["b"][q] < seeds["b"][q], (q, rc, seeds)


@pytest.mark.parametrize("q", [
    "tau",
    pytest.param("u", marks=pytest.mark.xfail(strict=True, reason=(
        "issue 9: on u the MPI loading differs from the serial one by 0.049 of the range, "
        "2.3x the serial run's rate-check noise (0.021); docs/dem.md, 'The whole plan under MPI'")))])
def test_the_mpi_run_differs_from_the_serial_one_by_the_rate_check_noise(q):
    """The same comparison within twice the serial run's own rate-check noise
    in the same measure (the noise is one draw of a random difference: the
    factor leaves room for its scatter)."""
    rc, _ = _mpi_against_serial()
    assert rc["b"][q] <= 2.0 * rc["noise"][q], (q, rc)
