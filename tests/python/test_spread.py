"""The seed spread as the yardstick (infilljoint.spread): an ensemble's
``*_std`` columns read with each leg, the calibration's rows weighted by
them (a single sample fitted as before, bit for bit), and `validate`'s
spread per leg beside each model's error, measured as the issue defines it
(one seed against the mean of the others), on ensembles made of synthetic
seeds (the relation plus each seed's noise) and on two folders."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import infilljoint as ij
from infilljoint import calibration, spread
from infilljoint import validation as V
from infilljoint.cli import main
from infilljoint.data import PathData, SeedSpread, load_dataset, load_path
from infilljoint.dataset import Dataset
from infilljoint.dem import scatter
from infilljoint.dem.ensemble import GENERATOR, write_mean
from infilljoint.synthetic import synthetic_dataset

HEADER = "gamma_mm,u_mm,tau_MPa,sigma_MPa"
STD = "gamma_mm_std,u_mm_std,tau_MPa_std,sigma_MPa_std"
TRUE = dict(N_gamma0=2.8, N_gamma_dil=3.0, G_gamma0=4.2, G_gammaf=1.0, N_u0=22.0, N_uf=7.0,
            G_u_max_plus=4.5, G_u_max_minus=15.0, phi_deg=31.0, phi_c_deg=11.0)


def _ensemble(root: Path, seeds=(1, 2, 3), noise=0.02, points=15) -> Path:
    """An ensemble folder as `dem ensemble` leaves it: one synthetic deck per
    seed (its own noise) in seedS/, the mean legs (write_mean) and metadata."""
    for s in seeds:
        d = synthetic_dataset(root / f"seed{s}", noise=noise, seed=s, points=points)
        (d / "index.json").write_text(json.dumps(json.loads((d / "index.json").read_text())["files"]))
    write_mean(root, list(seeds))
    (root / "metadata.json").write_text(json.dumps({"generator": GENERATOR, "seeds": list(seeds)}))
    return root


@pytest.fixture(scope="module")
def ens(tmp_path_factory):
    return _ensemble(tmp_path_factory.mktemp("spread") / "ens")


def _rows(f: Path) -> np.ndarray:
    return np.loadtxt(f, delimiter=",", skiprows=1)


# ------------------------------------------------------------ reading

def test_a_mean_leg_carries_its_std_and_a_subsample_keeps_the_rows(ens):
    p = load_path(ens / "cnl_5MPa.csv", "CNL")
    A = _rows(ens / "cnl_5MPa.csv")
    np.testing.assert_array_equal(p.spread.std["tau"], A[:, 6])
    np.testing.assert_array_equal(p.spread.band["u"][1], A[:, 1] + A[:, 5])
    q = p.subsample(5)
    idx = [int(np.flatnonzero(p.gamma == g)[0]) for g in q.gamma]
    np.testing.assert_array_equal(q.spread.std["tau"], A[idx, 6])
    assert load_path(ens / "seed1" / "cnl_5MPa.csv", "CNL").spread is None    # one sample


@pytest.mark.parametrize("header, row, match", [
    (HEADER + ",tau_MPa_std", "1,0,1,5,0.1", "missing gamma_mm_std, u_mm_std, sigma_MPa_std"),
    (HEADER + "," + STD, "1,0,1,5,0,0,-0.1,0", "line 3: tau_MPa_std: must be a finite standard deviation >= 0"),
    (HEADER + "," + STD, "1,0,1,5,0,0,nan,0", "line 3: tau_MPa_std: must be a finite"),
])
def test_a_bad_spread_column_is_refused_naming_file_line_and_column(tmp_path, header, row, match):
    f = tmp_path / "cnl_x.csv"
    zeros = ",0" * (len(header.split(",")) - 4)
    f.write_text(f"{header}\n0,0,0,5{zeros}\n{row}\n2,0,2,5{zeros}\n")
    with pytest.raises(ValueError, match=match) as e:
        load_path(f, "CNL")
    assert str(f) in str(e.value)


# -------------------------------------------------------- calibration

def test_row_weights_follow_one_over_the_floored_std():
    s = np.array([9.0, 1.0, 1.0, 1.0, 0.0])        # the start row (9) is not fitted
    p = PathData("x", "CNL", np.arange(5.0), 0 * s, 0 * s, 0 * s + 5.0,
                 spread=SeedSpread.of_std({"tau": s, "u": 0 * s}, {"tau": 0 * s, "u": 0 * s}, "t"))
    w_tau, w_u = spread.row_weights(p, ("tau", "u"))
    floor = spread.SPREAD_FLOOR * math.sqrt(3.0 / 4.0)        # x the RMS std of rows 1-4
    assert w_u is None                                        # no spread: residuals as they are
    np.testing.assert_allclose(w_tau / w_tau[0], [1.0, 1.0, 1.0, 1.0 / floor], rtol=1e-14)
    assert np.sqrt(np.mean(w_tau ** 2)) == pytest.approx(1.0, rel=1e-14)
    assert spread.row_weights(p.subsample(None), ("tau",)) is not None
    p.spread = None
    assert spread.row_weights(p, ("tau", "u")) is None


def _fit(legs, **kw):
    return calibration.calibrate(data=Dataset(legs), free=["phi_deg", "G_gamma0"], max_points=15, **kw)


def test_a_single_sample_folder_fits_bit_for_bit_as_without_the_weighting(ens, monkeypatch):
    """One seed's folder: the same parameters, to the last bit, as the fit with the
    weighting step taken out (the code before it); a zero spread (a stand-in's
    identical seeds) is no weighting either; the ensemble's mean is fitted otherwise."""
    single = load_dataset(ens / "seed1")
    zero = [PathData(**{**p.__dict__, "spread": SeedSpread.of_std(
        {q: 0.0 * getattr(p, q) for q in ("gamma", "u", "tau", "sigma")},
        {q: getattr(p, q) for q in ("gamma", "u", "tau", "sigma")}, "zero")}) for p in single]
    mean = load_dataset(ens)
    now = [_fit(single).parameters.to_dict(), _fit(zero).parameters.to_dict(), _fit(mean).parameters.to_dict()]
    monkeypatch.setattr(calibration, "row_weights", lambda *_: None)
    before = [_fit(single).parameters.to_dict(), _fit(mean).parameters.to_dict()]
    assert now[0] == before[0] and now[1] == before[0]
    assert now[2]["phi_deg"] != before[1]["phi_deg"]


def test_rows_the_seeds_disagree_on_pull_less():
    """CNL shears of the relation (phi 31 deg) whose mean tau is 10 % high past
    gamma = 2.5 mm, where the seeds' std is 30 times that of the rows before: the
    weighted fit's phi stays nearer 31 than the fit of the same means without the
    spread, and both lie above it (the bias pulls up)."""
    p = ij.Parameters(**TRUE)
    legs, plain = [], []
    for s in (1.0, 5.0, 20.0):
        r = ij.drive(p, ij.CNL(gamma=5.0), start=ij.Joint(p, sigma=s), points=40)
        d = {q: np.array(getattr(r, q)) for q in ("gamma", "u", "tau", "sigma")}
        late = d["gamma"] > 2.5
        d["tau"] = np.where(late, 1.1 * d["tau"], d["tau"])
        rng = np.ptp(d["tau"])
        std = {q: 0.0 * d[q] for q in d} | {"tau": np.where(late, 0.3 * rng, 0.01 * rng)}
        leg = load_path(d, "CNL", name=f"cnl_{s:g}")
        plain.append(leg)
        legs.append(PathData(**{**leg.__dict__, "spread": SeedSpread.of_std(std, d, "t")}))
    kw = dict(free=["phi_deg"], start=TRUE, max_points=40)
    weighted = calibration.calibrate(data=Dataset(legs), **kw).parameters.phi_deg
    unweighted = calibration.calibrate(data=Dataset(plain), **kw).parameters.phi_deg
    assert 31.0 < weighted < unweighted - 0.1, (weighted, unweighted)


# --------------------------------------------------------- validation

def test_the_ensemble_spread_is_one_seed_against_the_mean_of_the_others(ens):
    """The spread of a validation leg from the *_std columns equals the RMS over
    the three seeds and the rows of (seed - mean of the other two) / range of the
    mean, computed here from the seed folders (same rows: the grid is theirs);
    the CSVs' 6 digits allow 1e-4."""
    val = [p for p in load_dataset(ens) if Path(p.name).name == "cnl_5MPa.csv"]
    got = spread.validation_spread(val, ens)
    assert got["known"] and got["seeds"] == 3
    X = np.array([_rows(ens / f"seed{s}" / "cnl_5MPa.csv") for s in (1, 2, 3)])
    mean = _rows(ens / "cnl_5MPa.csv")[:, :4]
    for q, j in (("tau", 2), ("u", 1)):
        loo = [X[k, 1:, j] - np.delete(X, k, axis=0)[:, 1:, j].mean(axis=0) for k in range(3)]
        want = math.sqrt(np.mean(np.square(loo))) / np.ptp(mean[:, j])
        assert got["legs"]["cnl_5MPa.csv"][q] == pytest.approx(want, rel=1e-4)
        assert 0.01 < want < 0.2


def test_validate_an_ensemble_prints_error_spread_and_ratio(ens, tmp_path, capsys):
    out = tmp_path / "v"
    assert main(["validate", str(ens), "--out", str(out), "--max-points", "15", "--free", "phi_deg,G_gamma0",
                 "--no-figures"]) == 0
    text = capsys.readouterr().out
    s = json.loads((out / "validation.json").read_text())
    assert s["spread"]["seeds"] == 3 and "the 3 seeds of" in text
    rows = s["comparison"]
    assert {r["path"] for r in rows} == {"cnl_5MPa.csv", "cnl_10MPa.csv", "cns_5MPa_K2.csv", "cns_5MPa_K10.csv",
                                         "cns_5MPa_K50.csv"}
    for r in rows:
        assert r["spread"] == s["spread"]["legs"][r["path"]][r["quantity"]] and r["spread"] > 0
        for k in ("paper", "coulomb"):
            assert r["ratio_" + k] == pytest.approx(r[k] / r["spread"], rel=1e-12)
    worst = max(rows, key=lambda r: r["ratio_paper"])
    assert (f"the paper's relation: worst error / seed spread {worst['ratio_paper']:.2f} "
            f"({worst['path']}, {worst['quantity']})") in text
    assert "| seed spread | paper / spread | coulomb / spread |" in (out / "validation.md").read_text()


def test_one_sample_says_in_one_line_that_the_spread_is_not_known(tmp_path):
    d = synthetic_dataset(tmp_path / "data", noise=0.005, points=15)
    s = V.run_validation(d, tmp_path / "out", figures=False, max_points=15, free=["phi_deg"])
    lines = [x for x in V.comparison_text(s, markdown_table=False) if "spread" in x]
    assert len(lines) == 1 and lines[0].startswith("seed spread: ") and "not known" in lines[0]
    assert all("spread" not in r for r in s["comparison"])
    json.dumps(s["spread"], allow_nan=False)


def _cnl(d: Path, du: float, rows: int, legs=("cnl_sigma05",), dtau=0.0) -> Path:
    """A folder of CNL legs: u = 0.3 - 0.1 gamma + du, tau = 1 + 0.5 gamma + dtau."""
    d.mkdir()
    g = np.linspace(0.0, 5.0, rows)
    for leg in legs:
        np.savetxt(d / f"{leg}.csv", np.column_stack([g, 0.3 - 0.1 * g + du, 1 + 0.5 * g + dtau, 0 * g + 5.0]),
                   delimiter=",", header=HEADER, comments="", fmt="%.12g")
    (d / "index.json").write_text(json.dumps([{"file": f"{leg}.csv", "kind": "CNL", "sigma0_MPa": 5.0}
                                              for leg in legs]))
    return d


def test_two_folders_give_dem_checks_measure_and_the_band_between_them(tmp_path):
    a = _cnl(tmp_path / "a", 0.0, 101, ("cnl_sigma05", "cnl_other"))
    b = _cnl(tmp_path / "b", -0.05, 37, dtau=0.1)
    val = load_dataset(a)
    got = spread.validation_spread(val, a, b)
    want = {r["quantity"]: r["nrms"] for r in scatter.leg_differences(a, b)}
    assert got["legs"]["cnl_sigma05.csv"] == want and want["u"] == pytest.approx(0.1, rel=1e-9)
    assert want["tau"] == pytest.approx(0.1 / 2.5, rel=1e-9)
    assert got["legs"]["cnl_other.csv"] == {"tau": None, "u": None} and val[1].spread is None
    table = [{"path": Path(p.name).name, "kind": "CNL", "sigma0": 5.0, "K": 0.0, "rms_tau": 0.2, "rms_u": 0.3,
              "worst": 0.3} for p in val]
    text = V.comparison_text({"validation_paper": table, "validation_paper_worst": 0.3, "spread": got}, False)
    assert text[2].split()[2:] == ["0.3000", "0.1000", "3.0000"]                    # cnl_sigma05.csv u
    assert text[4].split()[2:] == ["0.3000", "—", "—"]                              # cnl_other.csv u
    assert f"seed spread not known for cnl_other.csv (not in {b}, or too short there)" in text
    assert "the paper's relation: worst error / seed spread 5.00 (cnl_sigma05.csv, tau); within the spread " \
           "(<= 1) on 0 of 2" in text
    lo, hi = val[0].spread.band["u"]
    np.testing.assert_allclose(lo, val[0].u - 0.05, atol=1e-12)
    np.testing.assert_allclose(hi, val[0].u, atol=1e-12)
    with pytest.raises(ValueError, match="is an ensemble folder"):
        spread.validation_spread(load_dataset(tmp_path / "a"), _ensemble(tmp_path / "e", (1, 2), points=8), b)


def test_spread_with_is_refused_on_an_ensemble_and_a_missing_folder(ens, tmp_path, capsys):
    for other in (str(ens / "seed1"), str(tmp_path / "nowhere")):
        assert main(["validate", str(ens), "--out", str(tmp_path / "v"), "--spread-with", other]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "--spread-with" in err
    assert not (tmp_path / "v").exists()


def test_std_columns_without_an_ensembles_seeds_are_not_a_spread(ens, tmp_path):
    d = tmp_path / "copy"
    d.mkdir()
    for f in [*ens.glob("*.csv"), ens / "index.json"]:     # the mean legs without metadata.json
        (d / f.name).write_text(f.read_text())
    val = [p for p in load_dataset(d) if p.kind == "CNL"]
    got = spread.validation_spread(val, d)
    assert not got["known"] and "names no ensemble's seeds" in got["why"]


def test_the_band_is_drawn_behind_the_curve_on_the_control_panels_only(ens):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from infilljoint.figures import _seed_band

    p = load_path(ens / "cns_5MPa_K10.csv", "CNS", stiffness=10.0)
    fig, (a1, a2) = plt.subplots(1, 2)
    _seed_band(a1, p, "gamma", "sigma", "C0")
    _seed_band(a2, p, "sigma", "tau", "C0")
    assert len(a1.collections) == 1 and not a2.collections
    ys = a1.collections[0].get_paths()[0].vertices[:, 1]
    lo, hi = p.spread.band["sigma"]
    assert ys.min() == pytest.approx(lo.min()) and ys.max() == pytest.approx(hi.max())
    plt.close(fig)


def test_calibrate_on_an_ensemble_says_its_rows_are_spread_weighted(ens, tmp_path, capsys):
    out = tmp_path / "fit"
    assert main(["calibrate", str(ens), "--out", str(out), "--free", "phi_deg", "--max-points", "15",
                 "--no-figures"]) == 0
    n = len(load_dataset(ens))
    assert (f"{n} of {n} legs are seed means: their rows weighted by the seed spread "
            f"(1/max(std, {spread.SPREAD_FLOOR:g} x the leg's RMS std)") in capsys.readouterr().out
    assert main(["calibrate", str(ens / "seed1"), "--out", str(tmp_path / "one"), "--free", "phi_deg",
                 "--max-points", "15", "--no-figures"]) == 0
    assert "seed means" not in capsys.readouterr().out


def test_the_coulomb_slip_joint_is_fitted_with_the_same_row_weights(ens, monkeypatch):
    """validate's Coulomb-slip joint on an ensemble: its fit changes when the spread
    weights are taken out, and a single sample's does not."""
    from infilljoint.coulomb import fit_coulomb

    mean, single = ([p for p in load_dataset(d) if p.kind == "CNL"] for d in (ens, ens / "seed1"))
    now = [fit_coulomb(legs, max_points=10)[0].to_dict() for legs in (mean, single)]
    monkeypatch.setattr(spread, "row_weights", lambda *_: None)
    before = [fit_coulomb(legs, max_points=10)[0].to_dict() for legs in (mean, single)]
    assert now[1] == before[1] and now[0] != before[0]
