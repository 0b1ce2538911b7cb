"""The rule of every command (issue 13): it writes only where told, never
replaces a file it did not create without --force, and refuses a bad
argument or input file before the long work, with one line naming the
file, the field and the rule (exit code 2). Each test reproduces a reported
defect."""
from __future__ import annotations

import json
import math
import pickle

import numpy as np
import pytest

import infilljoint as ij
from infilljoint import calibration
from infilljoint.calibration import NO_FRICTION_PATH, calibrate
from infilljoint.cli import main
from infilljoint.data import load_dataset
from refusals import refused as _refused

HEADER = "gamma_mm,u_mm,tau_MPa,sigma_MPa\n"



def _write_leg(path, r):
    ij.write_path(path, r.gamma, r.u, r.tau, r.sigma)


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """A lab-style folder, kinds from the file names, no index.json."""
    d = tmp_path_factory.mktemp("lab")
    p = ij.Parameters()
    for s in (1.0, 5.0):
        _write_leg(d / f"cnd_{s:g}MPa.csv", ij.drive(p, ij.CND(gamma=3.0), start=ij.Joint(p, sigma=s), points=15))
    _write_leg(d / "ctd_virgin.csv", ij.drive(p, ij.CTD(sigma=10.0), points=15))
    _write_leg(d / "cnl_5MPa.csv", ij.drive(p, ij.CNL(gamma=3.0), start=ij.Joint(p, sigma=5.0), points=15))
    return d


def _dem_folder(tmp_path, entries, rows=None):
    d = tmp_path / "dem"
    d.mkdir()
    (d / "cnl_a.csv").write_text(HEADER + (rows or "0,0,0,5\n1,-0.1,2,5\n2,-0.2,2.5,5\n"))
    (d / "index.json").write_text(json.dumps(entries))
    return d


# ------------------------------------------------------------ validate

def test_validate_synthetic_leaves_the_dem_folder_alone(tmp_path, monkeypatch, capsys):
    """Was: --synthetic wrote into data/dem (index.json, virgin CTD replaced)."""
    monkeypatch.chdir(tmp_path)
    dem = tmp_path / "data" / "dem"
    dem.mkdir(parents=True)
    (dem / "index.json").write_text("[]")
    (dem / "ctd_virgin_load.csv").write_text("mine")
    rc = main(["validate", "--synthetic", "--out", "o", "--no-figures", "--max-points", "12"])
    assert rc == 0
    assert (dem / "index.json").read_text() == "[]" and (dem / "ctd_virgin_load.csv").read_text() == "mine"
    assert sorted(p.name for p in dem.iterdir()) == ["ctd_virgin_load.csv", "index.json"]
    assert (tmp_path / "o" / "synthetic_data" / "index.json").exists()
    capsys.readouterr()
    # told to write the synthetic data into a folder with files: refused
    assert main(["validate", str(dem), "--synthetic", "--out", "o2"]) == 2
    _refused(capsys, str(dem), "DATA_DIR")
    assert (dem / "index.json").read_text() == "[]"
    # issue 27: --force replaces outputs, never a data folder's files
    assert main(["validate", str(dem), "--synthetic", "--out", "o2", "--force"]) == 2
    _refused(capsys, str(dem), "DATA_DIR")
    assert sorted(p.name for p in dem.iterdir()) == ["ctd_virgin_load.csv", "index.json"]


def test_validate_missing_data_folder_creates_nothing(tmp_path, capsys):
    """Was: "no legs found" after creating --out."""
    out = tmp_path / "out"
    assert main(["validate", str(tmp_path / "nowhere"), "--out", str(out)]) == 2
    _refused(capsys, "nowhere", "no such folder")
    assert not out.exists()


def test_validate_does_not_replace_existing_outputs(tmp_path, capsys, lab):
    out = tmp_path / "out"
    out.mkdir()
    (out / "validation.md").write_text("my notes")
    assert main(["validate", str(lab), "--out", str(out)]) == 2
    _refused(capsys, "validation.md", "--force")
    assert (out / "validation.md").read_text() == "my notes"


# ----------------------------------------------------------------- run

def _toml(tmp_path, text, name="path.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


LEGS = '[[legs]]\nkind = "CNL"\ngamma = 1.0\n'


def test_run_never_overwrites_its_input_or_an_existing_csv(tmp_path, capsys):
    """Was: [run] out = "self.toml" overwrote the input; the default lab.csv was replaced."""
    f = _toml(tmp_path, f'[start]\nsigma = 5.0\n[run]\nout = "{tmp_path / "self.toml"}"\n' + LEGS, "self.toml")
    before = f.read_text()
    assert main(["run", str(f)]) == 2
    _refused(capsys, "self.toml", "the run file", "itself", "--force or not")
    assert main(["run", str(f), "--force"]) == 2       # not even with --force
    capsys.readouterr()
    assert f.read_text() == before
    g = _toml(tmp_path, "[start]\nsigma = 5.0\n" + LEGS, "lab.toml")
    (tmp_path / "lab.csv").write_text("measured")
    assert main(["run", str(g)]) == 2
    _refused(capsys, "lab.csv", "--force")
    assert (tmp_path / "lab.csv").read_text() == "measured"
    assert main(["run", str(g), "--force"]) == 0
    assert ij.read_path(tmp_path / "lab.csv")["sigma"][0] == 5.0


@pytest.mark.parametrize("text,needles", [
    ("[parameters]\nphi = 29\n" + LEGS, ("[parameters]", "phi", "unknown key")),
    ("[start]\nsigma_Pa = 5e6\n" + LEGS, ("[start]", "sigma_Pa", "unknown key")),
    ("parameters = 5\n" + LEGS, ("parameters", "must be a table")),
    ('[legs]\nkind = "CNL"\ngamma = 1.0\n', ("legs", "array of tables")),
    ("[run]\npoints = 2.9\n" + LEGS, ("points", "integer")),
    ('[parameters]\nphi_deg = "29"\n' + LEGS, ("phi_deg", "number")),
    ("[parameters]\nphi_deg = -7.0\n" + LEGS, ("phi_deg",)),
    ('[[legs]]\nkind = "CNLL"\ngamma = 1.0\n', ("legs[0]", "kind", "CNLL")),
    ('[[legs]]\nkind = "CNL"\ngama = 1.0\n', ("legs[0]", "gama", "unknown key")),
    ("[start]\nsigma = 1.0\n", ("legs",)),
    ("[start\n", ("not valid TOML",)),
])
def test_run_file_errors_are_one_line(tmp_path, capsys, text, needles):
    """Was: tracebacks or cryptic messages; points = 2.9 became 2."""
    f = _toml(tmp_path, text)
    assert main(["run", str(f)]) == 2
    _refused(capsys, "path.toml", *needles)
    assert not (tmp_path / "path.csv").exists()


# ----------------------------------------------------------- calibrate

def test_calibrate_out_checked_before_the_fit(tmp_path, capsys, lab, monkeypatch):
    """Was: --out checked after the fit (traceback, rc 1, the fit lost)."""
    def no_fit(*_a, **_k):
        raise AssertionError("the fit must not start")

    monkeypatch.setattr(calibration, "calibrate", no_fit)
    f = tmp_path / "a_file"
    f.write_text("x")
    assert main(["calibrate", str(lab), "--out", str(f)]) == 2
    _refused(capsys, "a_file", "--out")
    (tmp_path / "o").mkdir()
    (tmp_path / "o" / "calibration.json").write_text("{}")
    assert main(["calibrate", str(lab), "--out", str(tmp_path / "o")]) == 2
    _refused(capsys, "calibration.json", "--force")


def test_calibrate_uses_every_leg_given(tmp_path, capsys, lab):
    """Was: "2 CND, 1 CTD, 0 CNL" on a lab folder: the only CNL leg silently left out.
    A missing --out folder is created (after the fit, not before)."""
    out = tmp_path / "new" / "folder"
    # --no-figures: the figures of calibrate are test_lab_data's (worked example, no empty panel)
    rc = main(["calibrate", str(lab), "--free", "N_gamma0,G_gamma0,phi_deg", "--max-points", "12", "--out", str(out),
               "--no-figures"])
    text = capsys.readouterr().out
    assert rc == 0
    assert "calibration legs: 1 CTD, 2 CND, 1 CNL, 0 CNS" in text
    fit = json.loads((out / "calibration.json").read_text())
    assert "phi_deg" in fit["determined"]


def test_phi_from_cnd_alone_is_not_determined(lab):
    """Was: phi "fitted" from CND alone (21.1 +- 0.4 deg) although CND never reaches the line."""
    paths = load_dataset(lab)
    fit = calibrate(cnd=[p for p in paths if p.kind == "CND"], ctd=[p for p in paths if p.kind == "CTD"],
                    free=["N_gamma0", "G_gamma0", "phi_deg"], max_points=12)
    assert "phi_deg" in fit.undetermined and fit.diagnosis["phi_deg"] == NO_FRICTION_PATH
    assert not math.isfinite(fit.uncertainty["phi_deg"])
    assert fit.parameters.phi_deg == pytest.approx(fit.start["phi_deg"])
    assert "NOT DETERMINED" in fit.report()


# ----------------------------------------------------------- index.json

@pytest.mark.parametrize("entries,needles", [
    ([{"file": "cnl_a.csv", "kind": "CNLL"}], ("kind", "CNLL")),
    ([{"file": "cnl_a.csv", "kind": "CNL"}, {"file": "missing.csv", "kind": "CND"}], ("missing.csv", "does not exist")),
    ([{"file": "cnl_a.csv", "kind": "CNS", "K": "10 MPa/mm"}], ("K", "number", "10 MPa/mm")),
    ([{"file": "cnl_a.csv", "kind": "CNS"}], ("K", "missing")),
    ([{"file": "cnl_a.csv", "kind": "CNL", "K": 10.0}], ("K", "CNL")),
    ([{"file": "cnl_a.csv", "kind": "CNL", "sigma0_MPA": 5.0}], ("sigma0_MPA", "unknown key")),
    ([None], ("entry 0", "object")),
    (None, ("index.json", "null")),
    ([{"file": "cnl_a.csv", "kind": None}], ("kind", "string")),
])
def test_index_json_errors_are_refused(tmp_path, capsys, entries, needles):
    """Was: unknown kinds and missing files skipped ("0 CNL", rc 0); K = "10 MPa/mm" read as 0
    (CNS replayed as CNL); null a TypeError traceback."""
    d = _dem_folder(tmp_path, entries)
    assert main(["calibrate", str(d), "--out", str(tmp_path / "o")]) == 2
    _refused(capsys, "index.json", *needles)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("rows,needles", [
    ("0,0,0,-5\n1,-0.1,2,-5\n2,-0.2,2.5,-5\n", ("sigma", "negative")),
    ("0,0,0,5e6\n0.001,-1e-4,2e6,5e6\n0.002,-2e-4,2.5e6,5e6\n", ("sigma_MPa", "Pa")),
])
def test_cnl_data_with_wrong_signs_or_units_refused(tmp_path, capsys, rows, needles):
    """Was: CNL data with sigma = -5 or in Pa/m accepted."""
    d = _dem_folder(tmp_path, [{"file": "cnl_a.csv", "kind": "CNL"}], rows)
    assert main(["calibrate", str(d)]) == 2
    _refused(capsys, "cnl_a.csv", *needles)


def test_csv_encoding(tmp_path):
    """Was: a decode error without the file name; a UTF-8 BOM gave "missing column gamma_mm"."""
    bom = tmp_path / "cnl_bom.csv"
    bom.write_bytes(b"\xef\xbb\xbf" + (HEADER + "0,0,0,1\n1,0,0.5,1\n").encode())
    assert ij.read_path(bom)["gamma"].tolist() == [0.0, 1.0]
    bad = tmp_path / "cnl_latin.csv"
    bad.write_bytes(HEADER.encode() + "0,0,0,1 \xb0\n".encode("latin-1"))
    with pytest.raises(ValueError, match=r"cnl_latin\.csv.*UTF-8"):
        ij.read_path(bad)


def test_unlisted_and_check_files_are_reported(tmp_path):
    d = _dem_folder(tmp_path, [{"file": "cnl_a.csv", "kind": "CNL", "sigma0": 5.0}])
    (d / "extra.csv").write_text(HEADER + "0,0,0,1\n")
    notes = []
    assert [p.kind for p in load_dataset(d, notes=notes)] == ["CNL"]
    assert any("extra.csv" in n and "not listed" in n for n in notes)


# ------------------------------------------------------------ Parameters

def test_parameters_type_and_scaling_errors():
    """Was: "C++ type '?'"; scaled(0, 1) etc. returned invalid objects; __setstate__ took phi = -7."""
    with pytest.raises(TypeError, match="N_gamma0 must be a number, got str"):
        ij.Parameters(N_gamma0="2.4")
    with pytest.raises(TypeError, match="phi_deg must be a number"):
        ij.Parameters(phi_deg=True)
    p = ij.Parameters()
    for f in ((0.0, 1.0), (-1.0, 1.0), (math.nan, 1.0), (1.0, 0.0), (1.0, math.inf)):
        with pytest.raises(ValueError, match="scaled"):
            p.scaled(*f)
    assert p.scaled(1e6, 1e-3).to_dict() == p.si().to_dict()
    state = p.__getstate__()
    q = ij.Parameters.__new__(ij.Parameters)
    with pytest.raises(ValueError, match="phi_deg"):
        q.__setstate__(dict(state, phi_deg=-7.0))
    with pytest.raises(ValueError, match="Parameters state"):
        ij.Parameters.__new__(ij.Parameters).__setstate__({k: v for k, v in state.items() if k != "N_u0"})
    assert pickle.loads(pickle.dumps(p)).to_dict() == p.to_dict()


def test_legs_are_bound_directly():
    """ij::Leg is a Python class of the core (no string tuples, no private _drive)."""
    from infilljoint import _core

    leg = ij.CNS(gamma=2.0, stiffness=5.0)._leg()
    assert isinstance(leg, _core.Leg) and (leg.kind, leg.target, leg.b, leg.e) == ("condition", 2.0, 1.0, 5.0)
    assert ij.CTD(sigma=3.0)._leg().kind == "ctd_sigma" and ij.CND(gamma=1.0)._leg().kind == "cnd"
    assert not hasattr(_core, "_drive")
    p = ij.Parameters()
    g, u, t, s, fin, _ = _core.drive(p, [_core.Leg.cnl(1.0)], ij.Joint(p, sigma=5.0), 1e-8, 4)
    assert len(g) == 5 and np.allclose(s, 5.0) and fin.gamma == pytest.approx(1.0)


def test_paper_does_not_replace_its_earlier_output(tmp_path, capsys):
    out = tmp_path / "paper"
    assert main(["paper", "--out", str(out), "--no-dem", "--no-plots", "--points", "5"]) == 0
    summary = (out / "summary.json").read_text()
    capsys.readouterr()
    assert main(["paper", "--out", str(out), "--no-dem", "--no-plots", "--points", "7"]) == 2
    _refused(capsys, "--out", "--force")
    assert (out / "summary.json").read_text() == summary
    assert main(["paper", "--out", str(out), "--no-dem", "--no-plots", "--points", "7", "--force"]) == 0
    assert json.loads((out / "summary.json").read_text())["points"] == 7
