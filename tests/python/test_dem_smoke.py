"""DEM companion deck (LIGGGHTS): smoke run in CI, full run on request.

    pytest -m dem tests/python/test_dem_smoke.py        # smoke, a few minutes (in the default run)
    pytest -m slow tests/python/test_dem_smoke.py       # dem tune on LIGGGHTS, ~2.5 min (the default
                                                        # run has its stand-in version)
    pytest -m dem_full tests/python/test_dem_smoke.py   # full deck, ~1 hour

Both skip cleanly when LIGGGHTS is not installed
(``apt-get install -y liggghts openmpi-bin``).
"""

from __future__ import annotations

import csv
import importlib
import importlib.util
import json
import math
import os
import sys
import types
from pathlib import Path

import numpy as np
import pytest
from test_dem_runner import fake  # noqa: F401  (the stand-in fixture)

ROOT = Path(__file__).resolve().parents[2]


def _load_dem():
    """Import infilljoint.dem without needing the compiled core."""
    try:
        return importlib.import_module("infilljoint.dem")
    except ImportError:
        pass
    for name in [k for k in sys.modules if k == "infilljoint" or k.startswith("infilljoint.")]:
        del sys.modules[name]
    pkg = types.ModuleType("infilljoint")
    pkg.__path__ = [str(ROOT / "python" / "infilljoint")]
    sys.modules["infilljoint"] = pkg
    return importlib.import_module("infilljoint.dem")


dem = _load_dem()
config = importlib.import_module("infilljoint.dem.config")
liggghts = importlib.import_module("infilljoint.dem.liggghts")
plan = importlib.import_module("infilljoint.dem.plan")

needs_liggghts = pytest.mark.skipif(
    liggghts.find_liggghts() is None,
    reason="LIGGGHTS not installed (apt-get install -y liggghts openmpi-bin)")


def read_csv(path):
    with Path(path).open() as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["gamma_mm", "u_mm", "tau_MPa", "sigma_MPa"], path
    return np.array([[float(x) for x in r] for r in rows[1:]])


def test_import_without_core():
    assert callable(dem.main)
    # the subpackage itself never imports the compiled core
    for f in (ROOT / "python" / "infilljoint" / "dem").glob("*.py"):
        assert "_core" not in f.read_text(), f


def test_plan_and_matrices():
    cfg = config.Config()
    kn, rmu = config.stiffness_matrices(cfg)
    R = np.asarray(cfg.radii)
    # equal radii: k_n = Y R (paper eq. 15) and rolling cap eta_r |Fn| R
    assert np.allclose(np.diag(kn), cfg.Y * R)
    assert np.allclose(np.diag(rmu), 2.0 * cfg.eta_r_used)
    dv = config.derived(cfg)
    branches, _ = plan.build_plan(cfg, dv, H=0.02)
    names = {leg.name for b in branches for leg in b.legs}
    for s in ("01", "05", "10", "20"):
        assert f"cnd_sigma{s}" in names and f"cnl_sigma{s}" in names
    assert "ctd_virgin_load" in names and "ctd_virgin_unload" in names
    assert sum(n.startswith("cns_sigma05") for n in names) == 3
    assert sum(n.startswith("ctd_after_cnl") for n in names) == 8


@pytest.fixture(scope="module")
def smoke_out(tmp_path_factory):
    if liggghts.find_liggghts() is None:
        pytest.skip("LIGGGHTS not installed (apt-get install -y liggghts openmpi-bin)")
    out = tmp_path_factory.mktemp("dem_smoke")
    jobs = "2" if (os.cpu_count() or 1) >= 2 else "1"
    rc = dem.main(["run", "--smoke", "--out", str(out), "--jobs", jobs, "--quiet"])
    assert rc == 0
    return out


@pytest.mark.dem
@pytest.mark.xdist_group("dem_smoke")  # one smoke run for both (tools/test.sh: --dist loadgroup)
@needs_liggghts
def test_smoke_files(smoke_out):
    index = json.loads((smoke_out / "index.json").read_text())
    meta = json.loads((smoke_out / "metadata.json").read_text())
    kinds = {e["kind"] for e in index}
    assert {"CTD", "CND", "CNL", "CNS"} <= kinds
    for e in index:
        A = read_csv(smoke_out / e["file"])
        assert len(A) >= 3 and np.all(np.isfinite(A))
        assert abs(A[0, 3] - e["sigma0_MPa"]) < 1e-3
    assert meta["sample"]["n_gouge"] > 100
    assert meta["liggghts_version"].startswith("LIGGGHTS")


@pytest.mark.dem
@pytest.mark.xdist_group("dem_smoke")  # one smoke run for both (tools/test.sh: --dist loadgroup)
@needs_liggghts
def test_smoke_physics(smoke_out):
    meta = json.loads((smoke_out / "metadata.json").read_text())
    qs = meta["quasi_static"]
    # servo tracking of CNL/CNS (rms over the leg)
    for name, t in qs["servo_tracking"].items():
        assert t["rms_rel_error"] < 0.02, (name, t)
    # CND holds the gap
    for name, d in qs["cnd_u_drift"].items():
        assert d["u_drift_mm"] < 0.005, (name, d)
    # virgin CTD: monotonic loading, closure positive
    A = read_csv(smoke_out / "ctd_virgin_load.csv")
    assert A[-1, 3] > 5.0 and A[-1, 1] > 0
    assert np.all(np.abs(A[:, 0]) < 1e-9)
    # dense sample dilates under CNL after a short contraction
    B = read_csv(smoke_out / "cnl_sigma05.csv")
    assert B[-1, 1] < B[:, 1].max() - 1e-3
    # sane mobilised friction (tau/sigma) along CNL
    x = B[len(B) // 2:, 2] / B[len(B) // 2:, 3]
    assert 0.2 < np.median(x) < 1.0
    # CND from 5 MPa: tau/sigma stays below the CNL value range
    C = read_csv(smoke_out / "cnd_sigma05.csv")
    assert np.all(C[:, 3] > 0) and np.max(C[:, 2] / C[:, 3]) < 1.0


@pytest.mark.dem_full
@needs_liggghts
def test_full_run(tmp_path, request):
    if "dem_full" not in (request.config.getoption("-m") or ""):
        pytest.skip("full DEM run (about an hour): select it with -m dem_full")
    out = tmp_path / "dem_full"
    rc = dem.main(["run", "--out", str(out), "--jobs", "2", "--quiet"])
    assert rc == 0
    meta = json.loads((out / "metadata.json").read_text())
    qs = meta["quasi_static"]
    for name, t in qs["servo_tracking"].items():
        assert t["rms_rel_error"] < 0.01, (name, t)
    assert qs["rate_halving"]["max_dtau_over_sigma0"] < 0.1


def test_tune_on_the_stand_in(fake, tmp_path, capsys):  # noqa: F811  (the imported fixture)
    """The short version of test_tune_smoke, on the stand-in LIGGGHTS (no
    physics): a progress line per run, tune.json and tune.md with every run
    and the sensitivity table, resumable (a second call re-runs nothing)."""
    out = tmp_path / "tune"
    args = ["tune", "--target", "paper", "--out", str(out), "--particles", "300",
            "--space", "P_used=0.04;0.25", "--space", "phi_compact_deg=0", "--jobs", "2"]
    assert dem.main(args) == 0
    lines = [l for l in capsys.readouterr().out.splitlines() if l.startswith("[")]
    assert len(lines) == 2 and all("score" in l for l in lines), lines
    res = json.loads((out / "tune.json").read_text())
    assert {r["key"] for r in res["runs"]} == {"base", "P_used=0.25"}
    assert [s["parameter"] for s in res["sensitivity"]] == ["P_used"]
    assert res["chosen"]["score"] == min(r["score"] for r in res["runs"])
    assert "Sensitivities" in (out / "tune.md").read_text()
    calls = len(fake.read_text().splitlines())
    assert dem.main(args) == 2                     # tune.json and tune.md are not replaced without --force
    assert dem.main(args + ["--force"]) == 0       # resumed: nothing is re-run
    assert all(r["reused"] for r in json.loads((out / "tune.json").read_text())["runs"])
    assert len(fake.read_text().splitlines()) == calls


@pytest.mark.dem
@pytest.mark.slow  # about 2.5 min of LIGGGHTS; test_tune_on_the_stand_in is its short version
@needs_liggghts
def test_tune_smoke(tmp_path, capsys):
    """dem tune on a smoke-size sample: one run per value, a progress line per
    run, the sensitivity of the figures to P, resumable (a second call reuses)."""
    out = tmp_path / "tune"
    args = ["tune", "--target", "paper", "--out", str(out), "--particles", "300",
            "--space", "P_used=0.04;0.25", "--space", "phi_compact_deg=0", "--jobs", "2"]
    assert dem.main(args) == 0
    lines = [l for l in capsys.readouterr().out.splitlines() if l.startswith("[")]
    assert len(lines) == 2 and all("score" in l for l in lines), lines
    res = json.loads((out / "tune.json").read_text())
    runs = {r["key"]: r for r in res["runs"]}
    assert set(runs) == {"base", "P_used=0.25"}
    for r in runs.values():
        f = r["figures"]
        assert all(math.isfinite(x) for x in f["ctd_sigma_MPa"][1:])
        assert 15.0 < f["phi_deg"] < 50.0 and math.isfinite(f["G_gamma0"])
    (sens,) = res["sensitivity"]
    # a 6x stiffer tangential spring raises the friction angle (+7.4 deg on
    # 500 particles) and stiffens the initial CND shear (G_gamma0 x1.43)
    assert sens["parameter"] == "P_used" and sens["phi_deg"] > 2.0 and sens["G_gamma0"] > 1.05, sens
    assert res["chosen"]["score"] == min(r["score"] for r in runs.values())
    assert "Sensitivities" in (out / "tune.md").read_text()
    assert dem.main(args) == 2                     # tune.json/tune.md are not replaced without --force
    assert dem.main(args + ["--force"]) == 0       # resumed: nothing is re-run
    res2 = json.loads((out / "tune.json").read_text())
    assert all(r["reused"] for r in res2["runs"])
