"""`validate` on shear reversal legs (reversal_*.csv: gamma 0 -> 2 -> 1 -> 3 mm):
the reader finds the stretches and refuses what is neither noise nor a turn, the
path drivers and the Coulomb-slip joint go backwards, the reversal figures
(infilljoint.reversal) match closed forms, and `validate` reports the models'
errors, the figures and the spread on legs built from the relation itself."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import infilljoint as ij
from infilljoint import reversal as R
from infilljoint import spread
from infilljoint import validation as V
from infilljoint.cli import main
from infilljoint.coulomb import CoulombSlip, replay_coulomb
from infilljoint.data import MONOTONIC_JITTER, PathData, SeedSpread, load_dataset, load_path
from infilljoint.dem.ensemble import GENERATOR, write_mean
from infilljoint.kinds import TURN_BACK
from infilljoint.replay import leg_for
from infilljoint.synthetic import synthetic_dataset

HEADER = "gamma_mm,u_mm,tau_MPa,sigma_MPa"
#: gamma 0 -> 2 -> 1 -> 3 mm at 0.01 mm a row: rows 0-200, 200-300, 300-500
G = np.concatenate([np.linspace(0, 2, 201), np.linspace(2, 1, 101)[1:], np.linspace(1, 3, 201)[1:]])
TURNS = (200, 300)


def _write(d: Path, name: str, kind: str, cols: dict, K: float = 0.0, sigma0: float | None = None) -> Path:
    d.mkdir(parents=True, exist_ok=True)
    np.savetxt(d / name, np.column_stack([cols[k] for k in ("gamma", "u", "tau", "sigma")]), delimiter=",",
               header=HEADER, comments="", fmt="%.12g")
    idx = d / "index.json"
    entries = json.loads(idx.read_text()) if idx.exists() else []
    entries.append({"file": name, "kind": kind, "sigma0_MPa": float(cols["sigma"][0] if sigma0 is None else sigma0)} |
                   ({"K_MPa_per_mm": K} if kind == "CNS" else {}))
    idx.write_text(json.dumps(entries))
    return d / name


def _epp(ks=10.0, limit=3.0, g=G):
    """Elastic-perfectly-plastic tau along 0 -> 2 -> 1 -> 3 mm (rows of G): slope ks, |tau| <= limit."""
    tau = np.empty_like(g)
    tau[:201] = np.minimum(ks * g[:201], limit)
    tau[201:301] = np.maximum(limit - ks * (2.0 - g[201:301]), -limit)
    tau[301:] = np.minimum(tau[300] + ks * (g[301:] - 1.0), limit)
    return tau


# ------------------------------------------------------------- the reader

def test_the_stretches_are_found_and_a_jitter_within_a_stretch_smoothed(tmp_path):
    g = G.copy()
    g[100] = g[99] - 0.5 * MONOTONIC_JITTER * 2.0    # a step back below the jitter of its 2 mm stretch
    f = _write(tmp_path, "reversal_cnl_sigma05.csv", "CNL", {"gamma": g, "u": 0 * g, "tau": 1 + 0 * g,
                                                             "sigma": 5 + 0 * g})
    p, = load_dataset(tmp_path, reversal=True)
    assert p.name == str(f) and p.turns == TURNS and p.kind == "CNL"
    assert p.gamma[100] == g[99] and np.all(np.diff(p.gamma[:201]) >= 0)      # smoothed to the running max
    np.testing.assert_allclose(p.distance[[200, 300, 500]], [2.0, 3.0, 5.0], atol=1e-12)
    q = p.subsample(40)
    assert q.gamma[list(q.turns)].tolist() == [2.0, 1.0] and len(q) <= 43
    assert np.diff(q.distance).max() <= 5.0 / 39 + 0.01 + 1e-9              # evenly in the distance (+ the turns)
    _write(tmp_path, "cnl_sigma05.csv", "CNL", {"gamma": G[:201], "u": 0 * G[:201], "tau": 1 + 0 * G[:201],
                                                "sigma": 5 + 0 * G[:201]})
    notes = []
    legs = load_dataset(tmp_path, notes=notes)                    # the calibration's reader skips it
    assert [Path(q.name).name for q in legs] == ["cnl_sigma05.csv"]
    assert notes == [f"{f}: not used: a shear reversal (gamma goes back within the leg), not read as a "
                     "monotonic leg"]


@pytest.mark.parametrize("row, back, why", [
    (120, 0.015, "less than a turn"),      # back by 0.015 mm: > jitter (0.002 of 2 mm), < a turn (0.03 of 3 mm)
    (120, 0.2, "turning twice"),          # back by 0.2 mm for one row and forward again: a turn and a turn back
])
def test_gamma_going_back_inside_a_stretch_is_refused_naming_file_and_rows(tmp_path, row, back, why):
    g = G.copy()
    g[row] = g[row - 1] - back
    f = _write(tmp_path, "reversal_cnd_sigma05.csv", "CND", {"gamma": g, "u": 0 * g, "tau": 1 + 0 * g,
                                                             "sigma": 5 + 0 * g})
    with pytest.raises(ValueError) as e:
        load_dataset(tmp_path, reversal=True)
    msg = str(e.value)
    assert msg.startswith(str(f)) and "\n" not in msg and why in msg
    assert f"at data rows {row}-{row + 1}" in msg                 # rows counted from 1 after the header
    assert f"{TURN_BACK:g} x the leg's range" in msg


def test_a_reversal_leg_that_never_turns_and_one_in_kpa_are_refused(tmp_path):
    g = np.linspace(0, 3, 31)
    _write(tmp_path / "a", "reversal_cnl_sigma05.csv", "CNL", {"gamma": g, "u": 0 * g, "tau": 1 + 0 * g,
                                                               "sigma": 5 + 0 * g})
    with pytest.raises(ValueError, match="never turns back"):
        load_dataset(tmp_path / "a", reversal=True)
    _write(tmp_path / "b", "reversal_cnl_sigma05.csv", "CNL", {"gamma": G, "u": 0 * G, "tau": 1e3 + 0 * G,
                                                               "sigma": 5e3 + 0 * G}, sigma0=5.0)
    with pytest.raises(ValueError, match="sigma_MPa: reaches 5000"):
        load_dataset(tmp_path / "b", reversal=True)


# ------------------------------------------------------ the path drivers

def test_the_drivers_go_back_when_the_target_is_below_gamma_with_their_control():
    """CND/CNL/CNS legs to 2, 1, 3 mm from 5 MPa: gamma runs back on the second leg
    in equal steps; du = 0 (CND), sigma held (CNL), sigma = 5 - K (u - u0) on one line
    across both turns (CNS); and replay along such a leg (one target per row)
    gives the same rows."""
    p = ij.Parameters()
    start = ij.drive(p, ij.CTD(sigma=5.0), points=10).final
    for kind, K in (("CND", 0.0), ("CNL", 0.0), ("CNS", 20.0)):
        r = ij.drive(p, [leg_for(kind, g, K) for g in (2.0, 1.0, 3.0)], start=start, points=20)
        np.testing.assert_allclose(np.diff(r.gamma[20:41]), -0.05, atol=1e-12)
        if kind == "CND":
            np.testing.assert_allclose(r.u, start.u, atol=1e-12)
        else:
            np.testing.assert_allclose(r.sigma, 5.0 - K * (r.u - start.u), atol=1e-6 * 5.0)
        leg = PathData("rev", kind, r.gamma, r.u, r.tau, r.sigma, K, turns=(20, 40))
        rep = V.replay(p, leg)
        for q in ("tau", "sigma", "u"):
            np.testing.assert_allclose(rep[q], getattr(r, q), atol=1e-5)


def test_the_coulomb_joint_unloads_at_ks_and_slips_backwards_at_minus_sigma_tan_phi():
    """CNL at 5 MPa, ks 10 MPa/mm, tan(phi) 0.6: tau is the elastic-perfectly-plastic
    closed form at every row (unloading at ks, slip at -3 MPa), and u dilates by
    tan(psi) per mm of slip either way (u > 0 closure: it falls)."""
    c = CoulombSlip(kn0=50.0, en=0.3, ks=10.0, phi_deg=math.degrees(math.atan(0.6)), psi_deg=10.0)
    r = replay_coulomb(c, PathData("rev", "CNL", G, 0 * G, 0 * G, 5 + 0 * G))
    np.testing.assert_allclose(r["tau"], _epp(), atol=1e-12)
    # slip forward from 0.3 to 2 mm, back from 1.4 to 1 mm (after 0.6 mm of elastic unloading)
    assert r["u"][200] == pytest.approx(-math.tan(math.radians(10.0)) * (2.0 - 0.3), abs=1e-9)
    assert r["u"][260] == pytest.approx(r["u"][200], abs=1e-12)        # elastic on the way back to -3 MPa
    assert r["u"][300] == pytest.approx(r["u"][200] - math.tan(math.radians(10.0)) * 0.4, abs=1e-9)
    np.testing.assert_allclose(r["sigma"], 5.0)
    f = R.measure(r, "CNL", TURNS)
    assert f["k_unload"] == pytest.approx(10.0, rel=1e-9) and f["x_back_end"] == pytest.approx(-0.6, rel=1e-12)


# ---------------------------------------------------------- the figures

def test_the_figures_of_an_elastic_perfectly_plastic_leg_are_its_closed_form():
    """ks 10 MPa/mm, limit 3 MPa at sigma 5: unloading and reload stiffness ks, tau = 0
    after limit / ks = 0.3 mm back, -tan(phi) = -0.6 at the end of the way back, the
    reload back on the limit at the turn's gamma; u closing at 0.5 mm per mm back
    (the normal rates, at the turn and after tau = 0); the monotonic leg rejoined
    (its u from another start: compared as the change from each leg's start)."""
    u = np.concatenate([np.zeros(201), 0.5 * (2.0 - G[201:301]), 0.5 + 0 * G[301:]])
    leg = {"gamma": G, "u": u, "tau": _epp(), "sigma": 5 + 0 * G}
    mono = {"gamma": np.linspace(0, 3, 31), "u": np.where(np.linspace(0, 3, 31) >= 2.0, 0.5, 0.0) + 0.1,
            "tau": np.minimum(10 * np.linspace(0, 3, 31), 3.0), "sigma": 5 + 0 * np.linspace(0, 3, 31)}
    f = R.measure(leg, "CNL", TURNS, monotonic=mono)
    want = {"k_unload": 10.0, "normal_rate": 0.5, "back_to_zero": 0.3, "normal_rate_after_zero": 0.5,
            "x_back_end": -0.6, "k_reload": 10.0, "reload_gap": 0.0, "rejoin_tau": 0.0, "rejoin_u": 0.0}
    assert f.keys() == want.keys()
    for k, v in want.items():
        assert f[k] == pytest.approx(v, abs=1e-9), k
    # the window matters: over 0.5 mm back the line through tau's kink is softer
    assert R.measure(leg, "CNL", TURNS, window=0.8)["k_unload"] < 9.0
    # a leg sheared the other way first reads the same
    mirrored = dict(leg, gamma=-G, tau=-_epp())
    g = R.measure(mirrored, "CNL", TURNS)
    for k in ("k_unload", "back_to_zero", "x_back_end", "k_reload", "reload_gap"):
        assert g[k] == pytest.approx(want[k], abs=1e-9), k
    # a leg that never gets back to tau = 0, and one without a second turn
    h = R.measure(dict(leg, tau=_epp() + 10.0), "CNL", TURNS)
    assert h["back_to_zero"] is None and h["normal_rate_after_zero"] is None
    one = {k: v[:301] for k, v in leg.items()}
    assert R.measure(one, "CNL", (200,))["k_reload"] is None
    with pytest.raises(ValueError, match="turning rows"):
        R.measure(leg, "CNL", ())


# ------------------------------------------------- validate on reversal legs

@pytest.fixture(scope="module")
def exact(tmp_path_factory):
    """The deck's legs and its three reversal legs from Table 2 itself (no noise),
    validated from Table 2 with phi free: the fit is Table 2 (phi to 1e-4 deg)."""
    root = tmp_path_factory.mktemp("rev")
    d = synthetic_dataset(root / "data", ij.Parameters(), noise=0.0, points=20, reversal=True)
    return d, V.run_validation(d, root / "out", max_points=15, free=["phi_deg"], figures=False,
                               start=ij.Parameters().to_dict())


def test_the_relation_predicts_its_own_reversal_legs_and_coulomb_does_not(exact):
    d, s = exact
    rev = {"reversal_cnl_5MPa.csv", "reversal_cns_5MPa_K10.csv"}
    fitted = {f for v in s["calibration_paths"].values() for f in v}
    assert not rev & fitted                                                       # never fitted
    # the CND reversal is fitted by the extended relation only (as its stretches); not here
    assert not any(f.startswith("reversal_cnd") for f in fitted | set(s["validation_paths"]))
    assert s["calibration_paths_extended"] == []
    assert rev <= set(s["validation_paths"])
    rows = [r for r in s["comparison"] if r["path"] in rev]
    assert {r["path"] for r in rows} == rev and len(rows) == 4
    for r in rows:
        assert r["paper"] < 1e-5, r          # the relation along its own path: the fit's and solver's error
        assert r["coulomb"] > 0.05, r
    # the figures: the data's are the relation's, to the same error; Coulomb's unloading is its ks
    for leg in rev:
        figs = s["reversal"][leg]["figures"]
        for k, v in figs["data"].items():
            if v is not None:
                assert figs["paper"][k] == pytest.approx(v, abs=2e-3 * max(1.0, abs(v))), (leg, k)
        assert figs["coulomb"]["k_unload"] == pytest.approx(s["coulomb"]["parameters"]["ks"], rel=1e-6)
    cnl = s["reversal"]["reversal_cnl_5MPa.csv"]
    assert cnl["monotonic"] == "cnl_5MPa.csv" and cnl["figures"]["data"]["normal_rate"] > 0.1   # it closes
    assert cnl["seed_std"] is None
    md = (d.parent / "out" / "validation.md").read_text()
    assert "## Shear reversal" in md and "| unloading stiffness -dtau/ds, first 0.1 mm back (MPa/mm) |" in md


def test_validate_prints_the_reversal_figures_for_each_leg(tmp_path, capsys):
    d = synthetic_dataset(tmp_path / "data", noise=0.0, points=12, reversal=True)
    assert main(["validate", str(d), "--out", str(tmp_path / "v"), "--max-points", "12", "--free", "phi_deg",
                 "--no-figures"]) == 0
    text = capsys.readouterr().out
    s = json.loads((tmp_path / "v" / "validation.json").read_text())
    assert "shear reversal figures, the data beside each model" in text
    for leg, r in s["reversal"].items():
        assert f"{leg} ({r['kind']}, monotonic leg {r['monotonic']})" in text
        k = r["figures"]
        line = next(x for x in text.splitlines() if x.startswith("unloading stiffness") and
                    f"{k['data']['k_unload']:.3f}" in x)
        assert line.split()[-3:] == [f"{k[c]['k_unload']:.3f}" for c in ("data", "paper", "coulomb")]


# ------------------------------------------------------------ the spread

def _ensemble(root: Path, seeds=(1, 2, 3)) -> Path:
    for s in seeds:
        d = synthetic_dataset(root / f"seed{s}", noise=0.02, seed=s, points=12, reversal=True)
        (d / "index.json").write_text(json.dumps(json.loads((d / "index.json").read_text())["files"]))
    write_mean(root, list(seeds))
    (root / "metadata.json").write_text(json.dumps({"generator": GENERATOR, "seeds": list(seeds)}))
    return root


def test_an_ensembles_reversal_leg_carries_its_spread_and_its_figures_seed_std(tmp_path):
    ens = _ensemble(tmp_path / "ens")
    rev = [p for p in load_dataset(ens, reversal=True) if p.turns]
    assert len(rev) == 3 and all(len(p.turns) == 2 and p.spread is not None for p in rev)
    got = spread.validation_spread(rev, ens)
    p = next(p for p in rev if p.kind == "CNL")
    want = math.sqrt(3 / 2) * np.sqrt(np.mean(p.spread.std["tau"][1:] ** 2)) / np.ptp(p.tau)
    assert got["legs"]["reversal_cnl_5MPa.csv"]["tau"] == pytest.approx(want, rel=1e-12) and want > 0
    mono = [q for q in load_dataset(ens) if Path(q.name).name == "cnl_5MPa.csv"]
    std, source = R._figures_seed_std(p, mono[0], ens, None)
    seeds = [R.measure(load_path(ens / f"seed{s}" / "reversal_cnl_5MPa.csv", "CNL", reversal=True),
                       monotonic=load_path(ens / f"seed{s}" / "cnl_5MPa.csv", "CNL")) for s in (1, 2, 3)]
    assert std["k_unload"] == pytest.approx(np.std([f["k_unload"] for f in seeds], ddof=1), rel=1e-12)
    assert std["k_unload"] > 0 and source == "the 3 seeds' own legs"


def test_spread_with_reads_a_second_samples_reversal_leg_on_the_distance(tmp_path):
    """B's reversal leg is A's with tau + 0.1 MPa and 20 rows per mm instead of 100:
    the spread of tau is 0.1 / A's range of tau, the band 0.1 wide."""
    def leg(d, rows_per_mm, dtau):
        g = np.concatenate([np.linspace(0, 2, 2 * rows_per_mm + 1), np.linspace(2, 1, rows_per_mm + 1)[1:],
                            np.linspace(1, 3, 2 * rows_per_mm + 1)[1:]])
        s = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(g)))])
        _write(d, "reversal_cnl_sigma05.csv", "CNL", {"gamma": g, "u": 0.1 * s, "tau": 1 + 0.2 * s + dtau,
                                                      "sigma": 5 + 0 * g})
    for d, rows, dtau in ((tmp_path / "a", 100, 0.0), (tmp_path / "b", 20, 0.1)):
        leg(d, rows, dtau)
        g = np.linspace(0, 3, 31)
        _write(d, "cnl_sigma05.csv", "CNL", {"gamma": g, "u": 0.1 * g, "tau": 1 + 0.2 * g, "sigma": 5 + 0 * g})
    val = [p for p in load_dataset(tmp_path / "a", reversal=True) if p.turns]
    got = spread.validation_spread(val, tmp_path / "a", tmp_path / "b")
    assert got["legs"]["reversal_cnl_sigma05.csv"]["tau"] == pytest.approx(0.1 / 1.0, rel=1e-9)
    assert got["legs"]["reversal_cnl_sigma05.csv"]["u"] == pytest.approx(0.0, abs=1e-12)
    lo, hi = val[0].spread.band["tau"]
    np.testing.assert_allclose(hi - lo, 0.1, atol=1e-9)


def test_the_reversal_figure_draws_each_leg_against_the_distance_with_its_seed_band(tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from infilljoint.figures import draw_reversal

    r = ij.drive(ij.Parameters(), [ij.CTD(sigma=5.0)] + [leg_for("CNS", g, 20.0) for g in (2.0, 1.0, 3.0)],
                 points=10)
    cols = {k: getattr(r, k)[10:] for k in ("gamma", "u", "tau", "sigma")}
    p = load_path(cols, "CNS", name="reversal_cns", stiffness=20.0, reversal=True)
    p.spread = SeedSpread.of_std({q: 0.05 + 0 * v for q, v in cols.items()}, cols, "mean +- 1 std")
    pred = {k: getattr(p, k) + 0.1 for k in ("gamma", "u", "tau", "sigma")}
    seen = []
    monkeypatch.setattr(plt, "close", seen.append)           # keep the figure to look at it
    out = draw_reversal([{"data": p, "label": "leg", "preds": {"Coulomb-slip joint": pred}}], tmp_path / "r.png",
                        "t")
    assert out == str(tmp_path / "r.png") and (tmp_path / "r.png").stat().st_size > 0
    a_tau, a_sigma, a_loop = seen[0].axes[:3]
    lo, hi = p.spread.band["sigma"]
    ys = a_sigma.collections[0].get_paths()[0].vertices[:, 1]
    assert ys.min() == pytest.approx(lo.min()) and ys.max() == pytest.approx(hi.max())
    np.testing.assert_allclose(a_tau.lines[0].get_xdata(), p.distance)            # the data on the distance
    np.testing.assert_allclose(a_loop.lines[0].get_xdata(), p.gamma)              # the loop on gamma
    assert not a_loop.collections and len(a_tau.collections) == 1
    assert draw_reversal([], tmp_path / "none.png", "t") is None and not (tmp_path / "none.png").exists()


def test_the_extended_relation_alone_also_fits_the_cnd_reversal(tmp_path):
    """--extended: the CND reversal's stretches are calibration legs of the extended relation
    only; validation.md lists their residuals in its column, the others' empty."""
    d = synthetic_dataset(tmp_path / "data", ij.Parameters(), noise=0.0, points=12, reversal=True)
    s = V.run_validation(d, tmp_path / "out", max_points=12, free=["phi_deg"], extended=True, figures=False,
                         start=ij.Parameters().to_dict())
    stretches = [f"reversal_cnd_5MPa.csv:{k}" for k in range(3)]
    assert s["calibration_paths_extended"] == stretches
    assert not set(stretches) & {f for v in s["calibration_paths"].values() for f in v}
    assert [p["name"].endswith(tuple(stretches)) for p in s["fit_extended"]["paths"]].count(True) == 3
    md = (tmp_path / "out" / "validation.md").read_text()
    assert all(f"| {n} | CND | — | " in md for n in stretches)
