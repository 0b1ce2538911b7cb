"""`infilljoint dem ensemble`: seeds as Dask tasks on a 2-worker LocalCluster
with the stand-in LIGGGHTS (fake_liggghts.py); resume, a failed seed, the
seed runs ended with the ensemble; the mean and spread on a common grid on
hand-made seed folders. Real LIGGGHTS: the smoke ensemble, marked dem."""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from test_dem_runner import _alive, _wait_for, fake  # noqa: F401  (the stand-in fixture)

pytest.importorskip("distributed")

from infilljoint.data import load_dataset  # noqa: E402
from infilljoint.dem import main as dem_main  # noqa: E402
from infilljoint.dem.ensemble import STD_HEADER, parse_seeds, write_mean  # noqa: E402
from infilljoint.dem.figures import macro_figures  # noqa: E402
from infilljoint.dem.liggghts import find_liggghts  # noqa: E402
from infilljoint.outputs import Refusal  # noqa: E402

HERE = Path(__file__).resolve().parent
# a small plan: one stress, one CNS, the CND and CNL reversals (the stand-in's runs take ~0.2 s each)
SMALL = ["--smoke", "--set", "sigma0_list=5", "--set", "cnl_stops=", "--set", "cns_K=20", "--set", "reversal_cns_K=",
         "--set", "cnd_ctd_gamma=5"]


def _ensemble(out, *args):
    return dem_main(["ensemble", "--out", str(out), "--workers", "2"] + SMALL + list(args))


def _read(f: Path):
    lines = f.read_text().splitlines()
    return lines[0].split(","), np.array([[float(x) for x in r.split(",")] for r in lines[1:]])


def test_two_seeds_on_two_workers_resume_and_keep_their_folders(fake, tmp_path, capsys):  # noqa: F811
    out = tmp_path / "ens"
    assert _ensemble(out, "--seeds", "1-2") == 0
    printed = capsys.readouterr().out
    assert "[seed 1] done" in printed and "[seed 2] done" in printed and "(2/2)" in printed
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["seeds"] == [1, 2] and meta["seeds_failed"] == []
    for s in (1, 2):
        assert json.loads((out / f"seed{s}" / "metadata.json").read_text())["config"]["seed"] == s
    # the seeds ran in two worker processes at once (both started before either ended)
    index = json.loads((out / "index.json").read_text())
    files = {e["file"] for e in index}
    assert {"cnl_sigma05.csv", "cns_sigma05_K20.csv", "reversal_cnl_sigma05.csv", "ctd_virgin_load.csv"} <= files
    header, A = _read(out / "reversal_cnl_sigma05.csv")
    assert header == ["gamma_mm", "u_mm", "tau_MPa", "sigma_MPa"] + STD_HEADER.split(",")
    # the stand-in ignores the seed: the mean is each seed's leg, the spread zero; the
    # reversal leg goes 0 -> 0.4 -> 0.2 -> 0.6 (paper mm x the length scale)
    g = A[:, 0]
    assert np.all(A[:, 4:] == 0.0)
    turns = np.flatnonzero(np.diff(np.sign(np.diff(g))) != 0) + 1
    assert g[0] == 0.0 and len(turns) == 2 and g[-1] == g.max()
    np.testing.assert_allclose(g[turns] / g[-1], [0.4 / 0.6, 0.2 / 0.6], rtol=1e-5)   # the turns on the grid
    # resumed: nothing runs again, the runs' records kept; an unfinished seed (no metadata) runs again alone
    runs = meta["runs"]
    fake.unlink()
    assert _ensemble(out, "--seeds", "1-2") == 0
    assert not fake.exists() and "finished earlier" in capsys.readouterr().out
    kept = json.loads((out / "metadata.json").read_text())["runs"]
    assert all(kept[s]["wall_s"] == runs[s]["wall_s"] and kept[s]["reused"] for s in ("1", "2"))
    # ... on an existing Dask cluster (--scheduler)
    (out / "seed2" / "metadata.json").unlink()
    from distributed import LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=":0") as cluster:
        assert _ensemble(out, "--seeds", "1-2", "--scheduler", cluster.scheduler_address) == 0
    calls = fake.read_text()
    assert str(out / "seed2") in calls and str(out / "seed1") not in calls
    printed = capsys.readouterr().out   # counted among this run's seeds, not with the kept seed 1
    assert "[seed 1] finished earlier" in printed and "[seed 2] done" in printed and "(1/1)" in printed
    assert json.loads((out / "metadata.json").read_text())["scheduler"].startswith("tcp://")
    # another deck into the same ensemble: refused before any work, in one line
    fake.unlink()
    assert _ensemble(out, "--seeds", "1-3", "--set", "gamma_max=1.0") == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "gamma_max" in err and "settings.toml" in err
    assert not fake.exists()


@pytest.mark.usefixtures("fake")
def test_a_failed_seed_is_reported_and_the_others_kept(tmp_path, capsys, monkeypatch):
    """Seed 3's LIGGGHTS fails on its CNL, seed 4's folder holds a run of other
    settings (not replaced, not run); seeds 1 and 2 finish and make the mean;
    the ensemble exits 1 and names both."""
    out = tmp_path / "ens"
    assert dem_main(["run", "--quiet", "--out", str(out / "seed4"), "--seed", "4"] + SMALL
                    + ["--set", "gamma_max=1.0"]) == 0
    before = (out / "seed4" / "metadata.json").read_text()
    monkeypatch.setenv("FAKE_FAIL", str(out / "seed3" / "work" / "br_cnl"))
    capsys.readouterr()
    assert _ensemble(out, "--seeds", "1-4") == 1
    cap = capsys.readouterr()
    assert "[seed 3] FAILED (exit 1" in cap.out and "failed: seed(s) 3, 4" in cap.err
    assert "[seed 4] FAILED" in cap.out and "gamma_max" in cap.out
    meta = json.loads((out / "metadata.json").read_text())
    assert (meta["seeds"], meta["seeds_failed"]) == ([1, 2], [3, 4])
    assert (out / "seed4" / "metadata.json").read_text() == before     # not touched
    assert "fake failure" in (out / "logs" / "seed3.log").read_text()
    assert (out / "cnl_sigma05.csv").is_file()


def _pids(work: Path) -> list:
    return _wait_for(work / "br_virgin.pid", timeout=120)


@pytest.mark.parametrize("sig", [signal.SIGTERM, pytest.param(signal.SIGINT, marks=pytest.mark.slow),
                                 pytest.param(signal.SIGHUP, marks=pytest.mark.slow)])
@pytest.mark.usefixtures("fake")
def test_the_seed_runs_end_with_the_ensemble(tmp_path, sig):
    """INT/TERM/HUP to the ensemble: every seed's dem run and its LIGGGHTS end
    (no orphans), the exit code is 128 + N, the same command resumes."""
    out = tmp_path / "ens"
    env = dict(os.environ, FAKE_SLEEP="br_virgin")
    proc = subprocess.Popen([sys.executable, "-m", "infilljoint.dem", "ensemble", "--seeds", "1-2",
                             "--out", str(out), "--workers", "2"] + SMALL, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        pids = [p for s in (1, 2) for p in _pids(out / f"seed{s}" / "work")]
        runs = [int(Path(f"/proc/{p}/stat").read_text().split(")")[-1].split()[1]) for p in pids[::2]]
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)    # closes the pipe (an open one is a ResourceWarning)
        assert proc.returncode == 128 + sig, err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    time.sleep(0.5)
    assert not any(_alive(p) for p in pids + runs), (pids, runs)
    assert "the same command resumes" in err
    assert json.loads((out / "metadata.json").read_text())["seeds_unfinished"] == [1, 2]


def _children(pid: int) -> list:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().split(")")[-1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _comm(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/comm").read_text().strip()
    except OSError:
        return ""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_a_seed_run_dies_with_its_worker(tmp_path):
    """The worker process running a task is killed (SIGKILL: no cleanup runs): the
    kernel ends the task's seed run (PR_SET_PDEATHSIG), so it is no orphan."""
    script = (f"from infilljoint.dem.ensemble import run_seed; run_seed(['sleep', '60'], {str(tmp_path / 'log')!r})")
    worker = subprocess.Popen([sys.executable, "-c", script])
    t0 = time.time()
    while not (kids := [k for k in _children(worker.pid) if _comm(k) == "sleep"]):      # after its exec
        assert time.time() - t0 < 30, "the seed run did not start"
        time.sleep(0.05)
    worker.kill()
    worker.wait(10)
    t0 = time.time()
    while _alive(kids[0]) and time.time() - t0 < 5:
        time.sleep(0.05)
    assert not _alive(kids[0])


@pytest.mark.parametrize("seeds", ["3-1", "5", "a-b", "1-2-3"])
def test_bad_seeds_are_refused_before_any_work(fake, tmp_path, capsys, seeds):  # noqa: F811
    out = tmp_path / "ens"
    assert _ensemble(out, "--seeds", seeds) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--seeds" in err
    assert not out.exists() and not fake.exists()


def test_parse_seeds():
    assert parse_seeds("1-3,7,2") == [1, 2, 3, 7]
    with pytest.raises(Refusal, match="at least 2"):
        parse_seeds("4-4")


def test_an_out_of_another_command_is_not_replaced(tmp_path, capsys):
    out = tmp_path / "ens"
    out.mkdir()
    (out / "metadata.json").write_text(json.dumps({"generator": "infilljoint.dem (python -m infilljoint.dem run)"}))
    assert _ensemble(out, "--seeds", "1-2") == 2
    assert "not an ensemble" in capsys.readouterr().err


# ------------------------------------------------------------------ the mean

def _seed_folder(d: Path, legs: dict):
    d.mkdir(parents=True)
    index = []
    for name, (kind, rows) in legs.items():
        with (d / f"{name}.csv").open("w") as f:
            f.write("gamma_mm,u_mm,tau_MPa,sigma_MPa\n")
            for r in rows:
                f.write(",".join(f"{x:.12g}" for x in r) + "\n")
        index.append({"file": f"{name}.csv", "kind": kind, "sigma0_MPa": float(rows[0][3]), "rows": len(rows),
                      "branch": name, "before": ["virgin sample"]})
    (d / "index.json").write_text(json.dumps(index))


def test_mean_and_spread_on_the_common_grid(tmp_path):
    """Three seeds: a CNL whose tau is a_s x gamma (a = 1, 2, 3) over 0-2, 0-3 and
    0-4 mm: the grid runs 0-2 mm on the shortest's rows; mean tau = 2 gamma,
    std = 1 x gamma. A CTD unloading from u0 = 1, 1.1, 1.2 mm: read from each
    seed's start, u's std is the start's, 0.1. A reversal (0 -> 2 -> 1 mm) on
    the distance travelled: gamma's mean goes back."""
    out = tmp_path / "ens"
    for s, a in ((1, 1.0), (2, 2.0), (3, 3.0)):
        gmax = 1.0 + s
        n = 11 + 10 * s
        g = np.linspace(0.0, gmax, n)
        cnl = [(x, 0.01 * x, a * x, 5.0) for x in g]
        u = np.linspace(0.0, 0.5, 21)
        ctd = [(0.0, 0.9 + 0.1 * s - x, 0.0, 5.0 - a * x) for x in u]
        rg = np.concatenate([np.linspace(0, 2, 21), np.linspace(1.9, 1.0, 10)])
        rev = [(x, 0.0, a * x, 5.0) for x in rg]
        _seed_folder(out / f"seed{s}", {"cnl_sigma05": ("CNL", cnl), "ctd_after_x_unload": ("CTD", ctd),
                                        "reversal_cnl_sigma05": ("CNL", rev)})
    index = write_mean(out, [1, 2, 3])
    assert [e["file"] for e in index] == ["cnl_sigma05.csv", "ctd_after_x_unload.csv", "reversal_cnl_sigma05.csv"]
    _, A = _read(out / "cnl_sigma05.csv")
    assert len(A) == 21 and A[-1, 0] == pytest.approx(2.0, abs=1e-12)
    np.testing.assert_allclose(A[:, 2], 2.0 * A[:, 0], atol=1e-5)
    np.testing.assert_allclose(A[:, 6], A[:, 0], atol=1e-5)          # tau_std = 1 x gamma
    np.testing.assert_allclose(A[:, 4], 0.0, atol=1e-12)             # the same gamma grid
    _, C = _read(out / "ctd_after_x_unload.csv")
    np.testing.assert_allclose(C[:, 1], 1.1 - np.linspace(0, 0.5, 21), atol=1e-6)
    np.testing.assert_allclose(C[:, 5], 0.1, rtol=1e-5)              # u_std: the starts' spread
    np.testing.assert_allclose(C[:, 3], 5.0 - 2.0 * np.linspace(0, 0.5, 21), atol=1e-5)
    _, R = _read(out / "reversal_cnl_sigma05.csv")
    assert R[:, 0].max() == pytest.approx(2.0, abs=1e-5) and R[-1, 0] == pytest.approx(1.0, abs=1e-5)
    np.testing.assert_allclose(R[:, 2], 2.0 * R[:, 0], atol=1e-5)
    entry = index[0]
    assert entry["rows"] == 21 and entry["sigma0_MPa"] == 5.0
    # the folder reads as a data folder: the means, the reversal leg skipped with a note
    notes = []
    paths = {Path(q.name).name: q for q in load_dataset(out, notes=notes)}
    assert set(paths) == {"cnl_sigma05.csv", "ctd_after_x_unload.csv"}
    np.testing.assert_allclose(paths["cnl_sigma05.csv"].tau, A[:, 2])
    assert any("reversal_cnl_sigma05.csv" in n and "shear reversal" in n for n in notes)
    assert set(macro_figures(out)["phi_cnl_deg"]) == {"cnl_sigma05"}         # not the reversal
    assert macro_figures(out)["phi_cnl_deg"]["cnl_sigma05"] == pytest.approx(
        math.degrees(math.atan(A[-1, 2] / 5.0)), abs=1e-3)


@pytest.mark.dem
@pytest.mark.slow
@pytest.mark.skipif(find_liggghts() is None, reason="LIGGGHTS not installed")
def test_smoke_ensemble_with_liggghts(tmp_path):
    """Two seeds of a one-stress smoke deck on real LIGGGHTS (pytest -m dem; about
    3 min on two busy cores, so also slow): the seeds differ, so the spread is not
    zero, and it is small beside the mean on the CNL."""
    out = tmp_path / "ens"
    assert _ensemble(out, "--seeds", "1-2", "--set", "reversal_gammas=", "--set", "gamma_max=0.5",
                     "--set", "n_particles=300") == 0
    _, A = _read(out / "cnl_sigma05.csv")
    assert np.all(np.isfinite(A)) and A[:, 6].max() > 0
    assert np.median(A[len(A) // 2:, 6] / A[len(A) // 2:, 2]) < 0.5
