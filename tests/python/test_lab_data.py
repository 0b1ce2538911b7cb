"""From a lab's direct-shear files to 3DEC properties (docs/guides/lab-data.md):
import (kinds told from the data, units and signs as stated, one-line
refusals), calibration on every leg kind (CNS with K, hold NAME=VALUE,
honest "not determined"), the exports, predict, and the exit codes."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import infilljoint as ij
from infilljoint import calibration, export, validation
from infilljoint.calibration import NO_FRICTION_PATH, calibrate
from infilljoint.cli import main
from infilljoint.data import load_dataset
from infilljoint.dataset import Dataset
from infilljoint.kinds import infer_kind, split_legs
from infilljoint.replay import replay
from refusals import refused as _refused

TRUE = dict(N_gamma0=2.8, N_gamma_dil=3.0, G_gamma0=4.2, G_gammaf=1.0, N_u0=22.0, N_uf=7.0, phi_deg=31.0,
            phi_c_deg=11.0)
POINTS = 20
HEADER = "gamma_mm,u_mm,tau_MPa,sigma_MPa\n"



def _legs():
    """Three tests of the relation with TRUE: a normal loading, a CNL and a CNS shear at 5 MPa."""
    p = ij.Parameters(**TRUE)
    return {"normal_loading": ij.drive(p, ij.CTD(sigma=10.0), points=POINTS),
            "cnl_5MPa": ij.drive(p, ij.CNL(gamma=6.0), start=ij.Joint(p, sigma=5.0), points=POINTS),
            "cns_5MPa": ij.drive(p, ij.CNS(gamma=6.0, stiffness=20.0), start=ij.Joint(p, sigma=5.0), points=POINTS)}


def write_lab_file(path, r, delim=";", stress_unit="kPa"):
    """As a lab writes it: description lines, named columns with units,
    stresses in kPa, the normal displacement zeroed at the start and
    growing with dilation."""
    f = {"kPa": 1e3, "MPa": 1.0}[stress_unit]
    lines = ["Direct shear test on a clay gouge, sample G3", "Machine: DS-200; operator A. Lab", "",
             delim.join(["Shear displacement (mm)", "Normal displacement (mm)", f"Shear stress [{stress_unit}]",
                         f"Normal stress [{stress_unit}]"])]
    u0 = r.u[0]
    for g, u, t, s in zip(r.gamma, r.u, r.tau, r.sigma):
        lines.append(delim.join(f"{v:.9g}" for v in (g, -(u - u0), t * f, s * f)))
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    d = tmp_path_factory.mktemp("lab_files")
    return [write_lab_file(d / f"{k}.txt", r, delim=";" if k != "cns_5MPa" else "\t") for k, r in _legs().items()]


# ------------------------------------------------------------ worked example

def test_worked_example_import_calibrate_export(tmp_path, lab, capsys):
    """docs/guides/lab-data.md, step by step: three lab exports (kPa,
    description lines, dilation positive) -> import -> calibrate with the
    3DEC export; the exported values equal Parameters.si() of the fit."""
    data = tmp_path / "legs"
    assert main(["import", *map(str, lab), "--out", str(data), "--dilation-positive"]) == 0
    text = capsys.readouterr().out
    assert "cnl_5MPa.txt" in text and ": CNL," in text and ": CNS," in text and ": CTD," in text
    index = json.loads((data / "index.json").read_text())["files"]
    kinds = {e["file"]: (e["kind"], e.get("K")) for e in index}
    assert kinds == {"normal_loading.csv": ("CTD", None), "cnl_5MPa.csv": ("CNL", None),
                     "cns_5MPa.csv": ("CNS", pytest.approx(20.0, rel=1e-3))}
    leg = ij.read_path(data / "cns_5MPa.csv")
    r = _legs()["cns_5MPa"]
    assert np.allclose(leg["sigma"], r.sigma, rtol=1e-8) and np.allclose(leg["u"], r.u - r.u[0], atol=1e-9)

    out = tmp_path / "cal"
    rc = main(["calibrate", str(data), "--out", str(out), "--export-3dec", str(out / "joint.dat"),
               "--export-json", str(out / "joint.json")])
    assert rc == 0
    fit = json.loads((out / "calibration.json").read_text())
    for k, v in TRUE.items():  # noise-free data of the relation: every fitted parameter comes back
        assert fit["parameters"][k] == pytest.approx(v, rel=1e-3), k
    # a normal loading from the virgin state cannot tell G_u_max_plus: held, and said so
    assert fit["held_at_start"] == ["G_u_max_plus"] and fit["parameters"]["G_u_max_plus"] == 3.7
    si = ij.Parameters(**fit["parameters"]).si().to_dict()
    lines = (out / "joint.dat").read_text().splitlines()
    assert "block contact jmodel assign infilljoint" in lines
    props = {}
    for ln in lines:
        if ln.startswith("block contact property"):
            w = ln.split(";")[0].split()
            assert w[5:] == ["range", "jmodel", "'infilljoint'"], ln
            props[w[3]] = float(w[4])
    assert list(props) == list(ij.Parameters.names) + ["tolerance"]
    for k in ij.Parameters.names:
        assert props[k] == pytest.approx(si[k], rel=1e-9, abs=0.0), k
    assert props["tolerance"] == 1e-8
    js = json.loads((out / "joint.json").read_text())
    assert js["properties"] == pytest.approx(dict(si, tolerance=1e-8), rel=1e-12)
    assert js["property_units"]["N_u0"] == "Pa/m" and js["property_units"]["phi_deg"] == "degrees"
    assert sorted(f.name for f in out.glob("fit_*.png")) == ["fit_cnl.png", "fit_cns.png", "fit_ctd.png"]


def test_export_units_come_from_the_core():
    assert export.unit_of("N_u0") == "stress/length" and export.unit_of("sigma_ref") == "stress"
    assert export.unit_of("dilatancy_slide") == "length" and export.unit_of("phi_deg") == "deg"
    txt = export.to_3dec(ij.Parameters())
    assert "block contact property sigma_ref" in txt and "1000000 range" in txt and "; Pa:" in txt


# --------------------------------------------------------------- refusals

@pytest.mark.parametrize("header,rows,opts,needles", [
    ("gamma;u;tau;sigma", "0;0;0;5\n1;0.1;1;5\n2;0.2;1.5;5\n", [], ("gamma", "no unit", "--units")),
    ("a (mm);b (mm);c (MPa);d (MPa)", "0;0;0;5\n1;0.1;1;5\n2;0.2;1.5;5\n", [], ("gamma", "found 'a (mm)'", "--columns")),
    ("gamma (mm);u (mm);tau (MPa);sigma (MPa)", "0;0;0;988\n1;0.1;300;988\n2;0.2;450;988\n", [],
     ("sigma", "988 MPa", "--units sigma=kPa")),
    ("gamma (mm);u (mm);tau (MPa);sigma (MPa)", "0;0;0;5\n0.001;0.0001;1;5\n0.002;0.0002;1.5;5\n", [],
     ("look like metres",)),
    ("gamma (mm);u (mm);tau (furlong);sigma (MPa)", "0;0;0;5\n1;0.1;1;5\n2;0.2;1.5;5\n", [], ("furlong",)),
    ("gamma (mm);u (mm);tau (MPa);sigma (MPa)", "0;0;0;5\n1;0.1;1;5\n2;0.2;1.5;5\n", ["--units", "sigma=bar"],
     ("--units", "bar")),
    ("x y z", "1 2 3\n", [], ("no header line",)),
])
def test_bad_lab_files_are_refused_in_one_line(tmp_path, capsys, header, rows, opts, needles):
    """Was: "missing column(s) gamma_mm, ..." without what was found; kPa read as MPa accepted."""
    f = tmp_path / "test.txt"
    f.write_text("my lab export\n" + header + "\n" + rows)
    out = tmp_path / "out"
    assert main(["import", str(f), "--out", str(out), *opts]) == 2
    _refused(capsys, *needles)
    assert not out.exists()  # a refused import writes nothing


def test_a_units_line_under_the_names_line(tmp_path):
    f = tmp_path / "cnl.tsv"
    f.write_text("test CNL 5\nTime\tgamma\tu\ttau\tsigma\ns\tmm\tmm\tkPa\tkPa\n"
                 "0\t0\t0\t0\t5000\n1\t1\t0.1\t1000\t5000\n2\t2\t0.2\t1500\t5000\n")
    assert main(["import", str(f), "--out", str(tmp_path / "o")]) == 0
    assert ij.read_path(tmp_path / "o" / "cnl.csv")["tau"].tolist() == [0.0, 1.0, 1.5]
    assert json.loads((tmp_path / "o" / "index.json").read_text())["files"][0]["kind"] == "CNL"


def test_dilation_positive_without_the_flag_is_refused(tmp_path, lab, capsys):
    """Was: dilation-positive u accepted (N_u0 417.7)."""
    out = tmp_path / "out"
    assert main(["import", str(lab[0]), "--out", str(out)]) == 2
    _refused(capsys, "normal_loading.txt", "--dilation-positive")
    assert main(["import", str(lab[2]), "--out", str(out)]) == 2
    _refused(capsys, "cns_5MPa.txt", "--dilation-positive")
    assert not out.exists()


def test_import_refuses_to_replace_and_states_override(tmp_path, lab, capsys):
    out = tmp_path / "out"
    assert main(["import", str(lab[1]), "--out", str(out), "--dilation-positive", "--kind", "CNS",
                 "--stiffness", "3"]) == 0
    e = json.loads((out / "index.json").read_text())["files"][0]
    assert (e["kind"], e["K"]) == ("CNS", 3.0)
    assert main(["import", str(lab[2]), "--out", str(tmp_path / "o2"), "--dilation-positive", "--kind", "CNS"]) == 0
    e = json.loads((tmp_path / "o2" / "index.json").read_text())["files"][0]
    assert (e["kind"], e["K"]) == ("CNS", pytest.approx(20.0, rel=1e-3))
    capsys.readouterr()
    assert main(["import", str(lab[1]), "--out", str(out), "--dilation-positive"]) == 2
    _refused(capsys, "--force")


def test_kinds_are_told_from_the_data():
    p = ij.Parameters(**TRUE)
    j = ij.Joint(p, sigma=5.0)
    for leg, kind in ((ij.CND(gamma=3.0), "CND"), (ij.CNL(gamma=3.0), "CNL"), (ij.CTD(sigma=9.0), "CTD")):
        r = ij.drive(p, leg, start=j, points=POINTS)
        assert infer_kind(r.gamma, r.u, r.tau, r.sigma).kind == kind
    r = ij.drive(p, ij.CNS(gamma=3.0, stiffness=7.5), start=j, points=POINTS)
    got = infer_kind(r.gamma, r.u, r.tau, r.sigma)
    assert got.kind == "CNS" and got.K == pytest.approx(7.5, rel=1e-3)


def test_kinds_of_the_dem_legs():
    """Every leg of data/dem (noisy DEM data) gets the kind its index.json gives, K within 0.1 %."""
    root = Path(__file__).resolve().parents[2] / "data" / "dem"
    entries = json.loads((root / "index.json").read_text())
    assert len(entries) == 24
    for e in entries:
        d = ij.read_path(root / e["file"])
        got = infer_kind(d["gamma"], d["u"], d["tau"], d["sigma"])
        assert got.kind == e["kind"], (e["file"], got)
        if e["kind"] == "CNS":
            assert got.K == pytest.approx(e["K_MPa_per_mm"], rel=1e-3), e["file"]


def test_a_shear_unload_reload_record_is_cut_into_legs(tmp_path):
    """A CNL test with an unload-reload: three legs, each CNL, each after the one before."""
    p = ij.Parameters(**TRUE)
    r = ij.drive(p, [ij.CNL(gamma=2.0), ij.CNL(gamma=1.0), ij.CNL(gamma=3.0)], start=ij.Joint(p, sigma=5.0),
                 points=POINTS)
    cuts = split_legs(r.gamma)
    assert [(s.start, s.stop) for s in cuts] == [(0, POINTS + 1), (POINTS, 2 * POINTS + 1), (2 * POINTS, 3 * POINTS + 1)]
    f = write_lab_file(tmp_path / "cnl_cycle.csv", r, delim=",", stress_unit="MPa")
    out = tmp_path / "legs"
    assert main(["import", str(f), "--out", str(out), "--dilation-positive"]) == 0
    idx = json.loads((out / "index.json").read_text())["files"]
    assert [(e["file"], e["kind"], e.get("before")) for e in idx] == [
        ("cnl_cycle_leg1.csv", "CNL", None), ("cnl_cycle_leg2.csv", "CNL", ["cnl_cycle_leg1"]),
        ("cnl_cycle_leg3.csv", "CNL", ["cnl_cycle_leg2"])]
    legs = load_dataset(out)
    assert legs[1].parent[0] is legs[0] and legs[1].gamma[-1] < legs[1].gamma[0]
    # the unload leg replays (gamma reversed) to the integrator's tolerance
    q = replay(p, legs[1])
    assert np.max(np.abs(q["tau"] - legs[1].tau)) < 1e-5
    # the three legs are fitted together: the unloading dilatancy ratio (3.5) from a start of 2.5
    fit = calibrate(data=Dataset(legs), free=["dilatancy_unload_ratio"], fix_constants=False,
                    start=dict(TRUE, dilatancy_unload_ratio=2.5), max_points=POINTS)
    assert fit.determined == ["dilatancy_unload_ratio"]
    assert fit.parameters.dilatancy_unload_ratio == pytest.approx(3.5, rel=1e-3)
    cnd = ij.drive(p, ij.CND(gamma=2.0), start=ij.Joint(p, sigma=5.0), points=POINTS)
    with pytest.raises(ValueError, match="determine none.*dilatancy_unload_ratio: CNL or CNS"):  # CND cannot
        calibrate(cnd=[cnd], free=["dilatancy_unload_ratio"], fix_constants=False, start=TRUE, max_points=POINTS)


# ------------------------------------------------------------- calibration

@pytest.fixture(scope="module")
def shear():
    p = ij.Parameters(**TRUE)
    j = ij.Joint(p, sigma=5.0)
    cnd = ij.drive(p, ij.CND(gamma=3.0), start=j, points=POINTS)
    ctd = ij.drive(p, ij.CTD(sigma=10.0), points=POINTS)
    cns = ij.drive(p, ij.CNS(gamma=3.0, stiffness=20.0), start=j, points=POINTS)
    return cnd, ctd, cns


def test_cns_legs_change_the_fit(shear):
    """Was: CNS refused for calibration. Without a shear reaching the line phi
    is held; with the CNS leg (and its K) it is fitted to the true 31 deg."""
    cnd, ctd, cns = shear
    free = ["G_gamma0", "G_gammaf", "phi_deg"]
    start = dict(TRUE, phi_deg=26.0, G_gammaf=1.5)
    without = calibrate(cnd=[cnd], ctd=[ctd], free=free, start=start, max_points=POINTS)
    assert without.diagnosis["phi_deg"] == NO_FRICTION_PATH and without.parameters.phi_deg == 26.0
    with_cns = calibrate(cnd=[cnd], ctd=[ctd], cns=[(cns, 20.0)], free=free, start=start, max_points=POINTS)
    assert "phi_deg" in with_cns.determined
    assert with_cns.parameters.phi_deg == pytest.approx(31.0, abs=0.05)
    assert with_cns.parameters.G_gammaf == pytest.approx(1.0, rel=0.02)
    # the K matters: the same leg given as K = 2 gives another (worse) fit
    wrong = calibrate(cnd=[cnd], ctd=[ctd], cns=[(cns, 2.0)], free=free, start=start, max_points=POINTS)
    assert wrong.cost > 100 * with_cns.cost


def test_single_cnd_leg_reports_only_true_statements(shear):
    """Issue 27 item 8: one CND leg wrote phi_c 2.8e-12 and N_gamma0 0.049 while
    saying "start value kept". Now what is held is exactly its start value, what
    moved is reported with its value, a bound is warned about."""
    cnd = shear[0]
    fit = calibrate(cnd=[cnd], max_points=POINTS)
    got = fit.parameters.to_dict()
    rep = fit.report()
    for k in fit.free:
        line = next(ln for ln in rep.splitlines() if ln.startswith(k + " "))
        if k in fit.held:
            assert got[k] == fit.start[k], k
            assert "held at its start value" in line
        elif k in fit.undetermined:
            assert f"to {got[k]:.4g}" in line and "moved" in line, line
    assert "start value kept" not in rep
    assert set(fit.held) >= {"N_u0", "N_uf", "G_u_max_plus", "G_u_max_minus", "phi_deg"}
    assert "a test that would determine each" in rep and "a CNL or CNS shear" in rep


def test_held_parameter_on_a_bound_keeps_its_start_exactly(shear):
    """A held parameter whose start lies on its box's bound (reversal_contraction
    starts at 1, its upper bound; nothing steps back on a monotonic CND leg) is
    written as that start, not as the start nudged inside the box for the fit
    (it was 0.999999 while the report said "held at its start value")."""
    fit = calibrate(cnd=[shear[0]], free=["N_gamma0", "reversal_contraction"],
                    start={"reversal_contraction": 1.0}, max_points=POINTS)
    assert "reversal_contraction" in fit.held
    assert fit.parameters.to_dict()["reversal_contraction"] == 1.0


def test_bound_warning_names_the_parameter(shear):
    cnd, ctd, cns = shear
    fit = calibrate(cnd=[cnd], cns=[(cns, 20.0)], free=["phi_deg"], start=TRUE,
                    bounds={"phi_deg": (20.0, 28.0)}, max_points=POINTS)
    assert fit.parameters.phi_deg == pytest.approx(28.0, abs=0.03)
    assert any(w.startswith("phi_deg = 28") and "upper bound" in w for w in fit.warnings)
    assert "WARNING: phi_deg" in fit.report()


def test_hold_name_value(shear):
    cnd, ctd, cns = shear
    fit = calibrate(cnd=[cnd], cns=[(cns, 20.0)], free=["G_gamma0", "phi_deg", "N_gamma0"],
                    hold=["phi_deg=30.5", "N_gamma0"], start=TRUE, max_points=POINTS)
    assert fit.parameters.phi_deg == 30.5 and fit.parameters.N_gamma0 == TRUE["N_gamma0"]
    assert fit.free == ["G_gamma0"]
    with pytest.raises(ValueError, match="cns.0.: a CNS leg needs its stiffness"):
        calibrate(cns=[{k: getattr(cns, k) for k in ("gamma", "u", "tau", "sigma")}])
    with pytest.raises(ValueError, match="cns.0.: a CNS leg needs its stiffness"):
        calibrate(cns=[cns])
    with pytest.raises(ValueError, match="phi_deg=.*number"):
        calibrate(cnd=[cnd], hold="phi_deg=abc")
    with pytest.raises(ValueError, match="unknown parameter"):
        calibrate(cnd=[cnd], hold="phii=3")


def test_dataset_input_is_checked(tmp_path, capsys, shear):
    """Low items of issue 27: the same CSV twice, a duplicate key in index.json,
    sigma0 in Pa, data in metres; and index.json weights."""
    cnd = shear[0]
    d = tmp_path / "d"
    d.mkdir()
    ij.write_path(d / "cnd_a.csv", cnd.gamma, cnd.u, cnd.tau, cnd.sigma)
    f = str(d / "cnd_a.csv")
    assert main(["calibrate", f, f, "--out", str(tmp_path / "o")]) == 2
    _refused(capsys, "cnd_a.csv", "given twice")
    (d / "index.json").write_text('[{"file": "cnd_a.csv", "kind": "CND", "kind": "CNL"}]')
    assert main(["calibrate", str(d), "--out", str(tmp_path / "o")]) == 2
    _refused(capsys, "index.json", '"kind" appears twice')
    (d / "index.json").write_text('[{"file": "cnd_a.csv", "kind": "CND", "sigma0": 5e6}]')
    assert main(["calibrate", str(d), "--out", str(tmp_path / "o")]) == 2
    _refused(capsys, "sigma0", "Pa")
    (d / "index.json").write_text('[{"file": "cnd_a.csv", "kind": "CND", "weight": 0.25}]')
    assert load_dataset(d)[0].weight == 0.25
    m = tmp_path / "m"
    m.mkdir()
    ij.write_path(m / "cnd_m.csv", cnd.gamma * 1e-3, cnd.u * 1e-3, cnd.tau, cnd.sigma)
    assert main(["calibrate", str(m), "--out", str(tmp_path / "o")]) == 2
    _refused(capsys, "cnd_m.csv", "metres")
    assert not (tmp_path / "o").exists()


def test_leg_weight_scales_its_residuals(shear):
    cnd, ctd, cns = shear
    a = calibrate(cnd=[cnd], free=["G_gamma0"], start=dict(TRUE, G_gamma0=3.0), max_points=POINTS, max_nfev=1)
    b = calibrate(cnd=[cnd], free=["G_gamma0"], start=dict(TRUE, G_gamma0=3.0), max_points=POINTS, max_nfev=1,
                  weights={"CND": 4.0})
    assert b.cost == pytest.approx(4.0 * a.cost, rel=1e-9)


# ----------------------------------------------------- predict, exit codes

def test_predict_replays_without_refit(tmp_path, shear, capsys):
    cnd, ctd, cns = shear
    d = tmp_path / "d"
    d.mkdir()
    ij.write_path(d / "cns_k20.csv", cns.gamma, cns.u, cns.tau, cns.sigma)
    ij.write_path(d / "cnd_5.csv", cnd.gamma, cnd.u, cnd.tau, cnd.sigma)
    (d / "index.json").write_text(json.dumps([{"file": "cns_k20.csv", "kind": "CNS", "K": 20.0},
                                              {"file": "cnd_5.csv", "kind": "CND"}]))
    par = tmp_path / "calibration.json"
    p = ij.Parameters(**dict(TRUE, phi_deg=29.0))
    par.write_text(json.dumps({"parameters": p.to_dict()}))
    out = tmp_path / "pred"
    assert main(["predict", str(d), "--parameters", str(par), "--out", str(out)]) == 0
    rep = json.loads((out / "prediction.json").read_text())
    legs = load_dataset(d)
    for leg in legs:
        want = replay(p, leg)
        got = ij.read_path(out / f"{leg.name.split('/')[-1][:-4]}_predicted.csv")
        assert np.allclose(got["tau"], want["tau"], rtol=1e-12)
        rms = rep["legs"][leg.name]["rms"]
        assert rms["tau"] == pytest.approx(validation.normalized_rms(leg, want)["tau"], rel=1e-12)
    assert rep["legs"][str(d / "cns_k20.csv")]["rms"]["tau"] > 0.01  # phi 29 against data of 31: seen
    assert sorted(f.name for f in out.glob("*.png")) == ["predict_cnd.png", "predict_cns.png"]
    bad = tmp_path / "bad.json"
    bad.write_text('{"parameters": {"phi_deg": -3}}')
    assert main(["predict", str(d), "--parameters", str(bad), "--out", str(tmp_path / "p2")]) == 2
    _refused(capsys, "bad.json", "phi_deg")


def _deck(tmp_path, levels=(1.0, 5.0, 20.0)):
    p = ij.Parameters(**TRUE)
    d = tmp_path / "deck"
    d.mkdir()
    for s in levels:
        r = ij.drive(p, ij.CNL(gamma=3.0), start=ij.Joint(p, sigma=s), points=12)
        ij.write_path(d / f"cnl_{s:g}.csv", r.gamma, r.u, r.tau, r.sigma)
    r = ij.drive(p, ij.CND(gamma=3.0), start=ij.Joint(p, sigma=5.0), points=12)
    ij.write_path(d / "cnd_5.csv", r.gamma, r.u, r.tau, r.sigma)
    return d


def test_validate_says_first_what_it_holds_out_and_exits_1_unconverged(tmp_path, capsys, monkeypatch):
    """Was: validate held a leg out without saying so, and exited 0 on "NOT converged"."""
    d = _deck(tmp_path)
    real = validation.calibrate
    monkeypatch.setattr(validation, "calibrate", lambda **kw: real(**kw, max_nfev=1))
    rc = main(["validate", str(d), "--out", str(tmp_path / "v"), "--no-figures", "--max-points", "12",
               "--free", "G_gamma0,phi_deg"])
    text = capsys.readouterr().out
    assert rc == 1 and "NOT converged" in text
    first = text.splitlines()[0]
    assert first.startswith("held out for validation (not fitted): cnl_5.csv")


def test_calibrate_exits_1_unconverged(tmp_path, monkeypatch):
    d = _deck(tmp_path)
    real = calibration.calibrate
    monkeypatch.setattr(calibration, "calibrate", lambda **kw: real(**kw, max_nfev=1))
    assert main(["calibrate", str(d), "--out", str(tmp_path / "c"), "--no-figures", "--max-points", "12"]) == 1
    assert json.loads((tmp_path / "c" / "calibration.json").read_text())["success"] is False


def test_validate_without_validation_legs_is_refused(tmp_path, capsys):
    """Was: exit 0 with an empty table and NaN."""
    d = _deck(tmp_path, levels=())
    assert main(["validate", str(d), "--out", str(tmp_path / "v"), "--no-figures"]) == 2
    _refused(capsys, "no validation legs")
    assert not (tmp_path / "v").exists()


def test_figures_have_no_empty_panel(tmp_path, shear):
    """calibrate --out draws one figure per kind present (no CND figure without CND legs)."""
    cnd, ctd, cns = shear
    d = tmp_path / "d"
    d.mkdir()
    ij.write_path(d / "cns_k20.csv", cns.gamma, cns.u, cns.tau, cns.sigma)
    ij.write_path(d / "ctd_v.csv", ctd.gamma, ctd.u, ctd.tau, ctd.sigma)
    (d / "index.json").write_text(json.dumps([{"file": "cns_k20.csv", "kind": "CNS", "K": 20.0},
                                              {"file": "ctd_v.csv", "kind": "CTD"}]))
    out = tmp_path / "o"
    assert main(["calibrate", str(d), "--out", str(out), "--free", "phi_deg,N_u0", "--max-points", "12"]) == 0
    assert sorted(f.name for f in out.glob("*.png")) == ["fit_cns.png", "fit_ctd.png"]
    assert not math.isnan(json.loads((out / "calibration.json").read_text())["cost"])


def test_contract_layout_with_dilation_positive_u_is_refused(tmp_path, capsys, shear):
    """Was: a CTD leg with u flipped accepted (N_u0 417.7)."""
    ctd = shear[1]
    d = tmp_path / "d"
    d.mkdir()
    ij.write_path(d / "ctd_flipped.csv", ctd.gamma, -ctd.u, ctd.tau, ctd.sigma)
    assert main(["calibrate", str(d), "--out", str(tmp_path / "o")]) == 2
    _refused(capsys, "ctd_flipped.csv", "u_mm", "dilation positive")


def test_import_never_replaces_its_input(tmp_path, capsys):
    r = _legs()["cnl_5MPa"]
    f = write_lab_file(tmp_path / "cnl.csv", r, delim=",", stress_unit="MPa")
    before = f.read_text()
    assert main(["import", str(f), "--out", str(tmp_path), "--dilation-positive", "--force"]) == 2
    _refused(capsys, "cnl.csv", "input")
    assert f.read_text() == before


def test_kpa_in_the_contract_layout_is_refused(tmp_path, capsys, shear):
    """Was: a kPa file read as MPa (sigma "988 MPa") accepted, exit 0, parameters on their bounds."""
    cnd = shear[0]
    d = tmp_path / "d"
    d.mkdir()
    ij.write_path(d / "cnd_kpa.csv", cnd.gamma, cnd.u, cnd.tau * 1e3, cnd.sigma * 1e3)
    assert main(["calibrate", str(d), "--out", str(tmp_path / "o")]) == 2
    _refused(capsys, "cnd_kpa.csv", "sigma_MPa", "kPa")


def test_calibrate_never_writes_over_an_input(tmp_path, capsys, shear):
    cnd = shear[0]
    d = tmp_path / "d"
    d.mkdir()
    ij.write_path(d / "cnd_5.csv", cnd.gamma, cnd.u, cnd.tau, cnd.sigma)
    before = (d / "cnd_5.csv").read_text()
    assert main(["calibrate", str(d), "--out", str(tmp_path / "o"), "--export-3dec", str(d / "cnd_5.csv"),
                 "--force"]) == 2
    _refused(capsys, "cnd_5.csv", "input")
    assert (d / "cnd_5.csv").read_text() == before and not (tmp_path / "o").exists()
