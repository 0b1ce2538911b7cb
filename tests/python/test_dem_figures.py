"""The macro figures of `infilljoint dem check DIR` on a synthetic data folder
whose figures are known by construction (no LIGGGHTS needed)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from test_dem_smoke import dem  # noqa: F401  (imports infilljoint.dem without the core)
import importlib

figures = importlib.import_module("infilljoint.dem.figures")
features = importlib.import_module("infilljoint.features")


def _write(d, name, kind, A):
    np.savetxt(d / f"{name}.csv", A, delimiter=",", header="gamma_mm,u_mm,tau_MPa,sigma_MPa",
               comments="", fmt="%.9g")
    return {"file": f"{name}.csv", "kind": kind, "gamma0_mm": float(A[0, 0]),
            "sigma0_MPa": float(A[0, 3])}


def _folder(tmp_path, ctd_scale=1.0, phi=29.0, phi_c=12.0, G0=3.8, N0=2.4):
    d = tmp_path
    index = []
    u = np.linspace(0.0, 0.6, 301)
    s_paper = np.interp(u, [0, 0.07, 0.21, 0.35, 0.58, 0.6], [0, 1, 5, 10, 20, 21])
    index.append(_write(d, "ctd_virgin_load", "CTD", np.column_stack(
        [0 * u, u, 0 * u, ctd_scale * s_paper])))
    # CND from 5 MPa: sigma falls at N0 to the transition, where tau/sigma = tan(phi_c)
    s0 = 5.0
    g_tr = 0.2
    s_tr = s0 - N0 * g_tr
    g = np.linspace(0.0, 1.0, 501)
    sig = np.where(g <= g_tr, s0 - N0 * g, s_tr + 3.0 * (g - g_tr))
    # tau rises at G0 initially and reaches tan(phi_c) s_tr at g_tr (quadratic in g)
    tau_tr = math.tan(math.radians(phi_c)) * s_tr
    c = (tau_tr - G0 * g_tr) / g_tr ** 2
    tau = np.where(g <= g_tr, G0 * g + c * g ** 2, tau_tr + 1.0 * (g - g_tr))
    index.append(_write(d, "cnd_sigma05", "CND", np.column_stack([g, 0 * g + 0.21, tau, sig])))
    # CNL at 5 and 10 MPa: peak tau/sigma = tan(phi) at 10 MPa, lower at 5 MPa
    for s, ph in ((5.0, phi - 2.0), (10.0, phi)):
        t = math.tan(math.radians(ph)) * s * np.sin(np.clip(g / 0.5, 0, 1) * math.pi / 2)
        index.append(_write(d, f"cnl_sigma{s:02.0f}", "CNL",
                            np.column_stack([g, 0.3 - 0.1 * g, t, 0 * g + s])))
    (d / "index.json").write_text(json.dumps(index))
    return d


def test_figures_of_a_folder_with_the_papers_figures(tmp_path):
    fig = figures.macro_figures(_folder(tmp_path))
    assert np.allclose(fig["ctd_sigma_MPa"], features.PAPER_DEM["ctd_sigma_MPa"], rtol=1e-6)
    assert fig["phi_deg"] == pytest.approx(29.0, abs=1e-6)
    # the transition is the sampled sigma minimum (row spacing 0.002 mm)
    assert fig["phi_c_deg"] == pytest.approx(12.0, abs=1e-6)
    assert fig["N_gamma0"] == pytest.approx(2.4, rel=1e-6)
    # G_gamma0 is a line fitted over the first quarter of the contractant part
    # of a curve whose slope grows from G0: within the curvature over that range
    assert fig["G_gamma0"] == pytest.approx(3.8, rel=0.2)
    m = figures.misfits(fig)
    assert all(abs(v) < 0.3 for v in m.values()), m
    assert "yes" in figures.table(fig) and "NO" not in figures.table(fig)


def test_misfits_measure_the_distance_in_tolerances(tmp_path):
    # CTD stresses x1.35 (the tolerance) and the friction angle 3 deg too high
    fig = figures.macro_figures(_folder(tmp_path, ctd_scale=1.35, phi=32.0, N0=4.8))
    m = figures.misfits(fig)
    assert m["ctd_0.21"] == pytest.approx(1.0, abs=1e-6)
    assert m["ctd_0.07"] == pytest.approx(math.log(1.35) / math.log(2.5), abs=1e-6)
    assert m["phi"] == pytest.approx(1.0, abs=1e-6)
    assert m["N_gamma0"] == pytest.approx(1.0, abs=1e-6)
    assert figures.score(fig) > figures.score(figures.macro_figures(_folder(tmp_path)))


def test_not_a_data_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="index.json"):
        figures.macro_figures(tmp_path)


# ------------------------------------------------ the committed DEM data

from test_dem_smoke import ROOT  # noqa: E402

DATA = ROOT / "data" / "dem"   # the tuned deck's full run (docs/dem.md, "The tuned full run")
# issue 9's first full run of the Table 1 deck, and the same deck and plan with the
# filtered servo, the held-load rest and the 1 MPa legs at half the rate (docs/dem.md)
UNFILTERED = ROOT / "data" / "dem_unfiltered"
FILTERED = ROOT / "data" / "dem_filtered"
# data/dem's plan loaded with `--np 2` (MPI) from data/dem's serially prepared sample
MPI = ROOT / "data" / "dem_mpi"

FIGURES = ["ctd_0.07", "ctd_0.21", "ctd_0.35", "ctd_0.58", "G_gamma0", "N_gamma0", "phi", "phi_c",
           "quasi_static"]
# per folder, the figures of issue 9's item 3 not met yet (strict xfail: they
# fail the suite the day they pass, so the test moves with the data)
NOT_YET = {
    DATA: {},
    MPI: {},
    UNFILTERED: {"phi_c": "phi_c 16.5 deg (12 +- 4)",
                 "quasi_static": "servo rms 2.3 % at 1 MPa, rest relaxation 9.6 % after the CNL at 5 MPa"},
    FILTERED: {"phi": "friction angle 32.5 deg (29 +- 3)", "phi_c": "phi_c 16.6 deg (12 +- 4)"},
}
CASES = [pytest.param(d, f, marks=pytest.mark.xfail(strict=True, reason=f"issue 9, open: {NOT_YET[d][f]}")
                      if f in NOT_YET[d] else ())
         for d in NOT_YET for f in FIGURES]


@pytest.mark.parametrize("folder,figure", CASES, ids=lambda v: v.name if hasattr(v, "name") else v)
def test_committed_dem_meets_the_papers_figure(folder, figure):
    """Computed from the committed CSV files, within the tolerances of issue 9:
    the macro figures, and the quasi-static control (servo rms, rest-phase
    relaxation of the CNL legs)."""
    f = figures.macro_figures(folder)
    if figure == "quasi_static":
        tol = features.PAPER_DEM_TOLERANCE
        assert f["servo_rms_max"] <= tol["servo_rms"], f["servo_rms_max"]
        assert f["rest_relaxation_max"] <= tol["rest_relaxation"], f["rest_relaxation_max"]
    else:
        m = figures.misfits(f)
        assert abs(m[figure]) <= 1.0, (figure, m[figure])


def test_the_mpi_run_loads_the_serial_sample_and_keeps_its_angles():
    """data/dem_mpi starts from data/dem's prepared sample (the same virgin
    state to the last digit) and differs from it only by the loading under
    MPI: its friction and characteristic angles stay within the serial run's
    rate-check noise expressed as an angle (largest abs(dtau)/sigma0 of the
    half-rate CNL, d phi = d(tau/sigma) cos^2 phi)."""
    serial, mpi = (json.loads((d / "metadata.json").read_text()) for d in (DATA, MPI))
    assert mpi["mpi_processes"] == 2 and serial["mpi_processes"] == 1
    assert mpi["sample"]["virgin_state"] == serial["sample"]["virgin_state"]
    fs, fm = figures.macro_figures(DATA), figures.macro_figures(MPI)
    dtau = serial["quasi_static"]["rate_halving"]["max_dtau_over_sigma0"]
    for angle in ("phi_deg", "phi_c_deg"):
        noise = math.degrees(dtau * math.cos(math.radians(fs[angle])) ** 2)
        assert abs(fm[angle] - fs[angle]) <= noise, (angle, fs[angle], fm[angle], noise)
