"""The DEM runner's rules (issue 13), on a stand-in for LIGGGHTS
(fake_liggghts.py): it owns its processes, never deletes or replaces what it
did not create, and refuses bad arguments before any work. Seconds, no
LIGGGHTS needed."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from infilljoint.dem import liggghts, main as dem_main
from infilljoint.dem.config import Config
from infilljoint.dem.liggghts import LiggghtsError, liggghts_version, run_jobs

HERE = Path(__file__).resolve().parent


@pytest.fixture
def fake(tmp_path, monkeypatch):
    """INFILLJOINT_LIGGGHTS -> the stand-in; returns the file its calls are logged to."""
    exe = tmp_path / "fake_liggghts"
    exe.write_text(f"#!/bin/sh\nexec {sys.executable} {HERE / 'fake_liggghts.py'} \"$@\"\n")
    exe.chmod(0o755)
    calls = tmp_path / "calls.txt"
    monkeypatch.setenv("INFILLJOINT_LIGGGHTS", str(exe))
    monkeypatch.setenv("FAKE_CALLS", str(calls))
    for k in ("FAKE_FAIL", "FAKE_SLEEP", "FAKE_STDERR_KB"):
        monkeypatch.delenv(k, raising=False)
    # the stand-in ends at once: polling its jobs every 0.5 s (LIGGGHTS runs take minutes)
    # would be most of a test's time
    monkeypatch.setattr(liggghts, "POLL_S", 0.02)
    return calls


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie (exited, not reaped yet) counts as gone
    stat = Path(f"/proc/{pid}/stat")
    return not (stat.exists() and stat.read_text().split(")")[-1].split()[0] == "Z")


def _wait_for(path: Path, timeout=20.0):
    t0 = time.time()
    while not path.exists() or not path.read_text().strip():
        assert time.time() - t0 < timeout, f"{path} did not appear"
        time.sleep(0.05)
    return [int(x) for x in path.read_text().split()]


def _drivers(work: Path, names):
    work.mkdir(parents=True, exist_ok=True)
    out = []
    for n in names:
        d = work / f"br_{n}.in"
        d.write_text("variable x equal 1\n")
        out.append((n, d, None))
    return out


def _run(args, out):
    return dem_main(["run", "--smoke", "--quiet", "--out", str(out)] + args)


# --------------------------------------------------------------- processes

@pytest.mark.usefixtures("fake")
def test_failed_branch_terminates_the_others(tmp_path, monkeypatch):
    """dem run --jobs N: one branch fails -> the other LIGGGHTS (and its children) are ended."""
    monkeypatch.setenv("FAKE_FAIL", "br_bad")
    monkeypatch.setenv("FAKE_SLEEP", "br_slow")
    work = tmp_path / "work"
    jobs = _drivers(work, ["slow", "bad"])
    with pytest.raises(LiggghtsError, match="fake failure"):
        # the failing job starts second: it fails while the sleeper runs
        run_jobs(os.environ["INFILLJOINT_LIGGGHTS"], jobs, work, 1, 2, True, {})
    pids = _wait_for(work / "br_slow.pid")
    time.sleep(0.2)
    assert not any(_alive(p) for p in pids), pids


def _one_job_script(work: Path, name: str, wrap: bool = False) -> str:
    """A Python program that runs one branch `name` in `work` through run_jobs
    (inside owned_processes() if `wrap`), for tests that need the runner as its own process."""
    call = (f"run_jobs(os.environ['INFILLJOINT_LIGGGHTS'], [({name!r}, work / 'br_{name}.in', None)], "
            "work, 1, 1, True, {})")
    return textwrap.dedent(f"""
        import os
        from pathlib import Path
        from infilljoint.dem.liggghts import owned_processes, run_jobs
        work = Path({str(work)!r}); work.mkdir()
        (work / "br_{name}.in").write_text("variable x equal 1\\n")
    """) + (f"with owned_processes():\n    {call}\n" if wrap else call + "\n")


@pytest.mark.usefixtures("fake")
def test_sigterm_terminates_running_liggghts(tmp_path):
    """SIGTERM to the runner: its LIGGGHTS process groups are ended, exit code 143."""
    work = tmp_path / "work"
    env = dict(os.environ, FAKE_SLEEP="br_slow")
    proc = subprocess.Popen([sys.executable, "-c", _one_job_script(work, "slow", wrap=True)], env=env)
    pids = _wait_for(work / "br_slow.pid")
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(30) == 128 + signal.SIGTERM
    time.sleep(0.2)
    assert not any(_alive(p) for p in pids), pids


@pytest.mark.usefixtures("fake")
def test_large_stderr_does_not_deadlock(tmp_path):
    """More than a pipe buffer (64 kB) of LIGGGHTS output: the run still finishes (output goes to files)."""
    work = tmp_path / "work"
    env = dict(os.environ, FAKE_STDERR_KB="256")
    r = subprocess.run([sys.executable, "-c", _one_job_script(work, "a")], env=env, timeout=60, check=False)
    assert r.returncode == 0
    assert (work / "br_a.stderr").stat().st_size >= 256 * 1024


def test_version_probe_runs_outside_the_users_folder(fake, tmp_path, monkeypatch):
    """`liggghts -h` truncates ./log.liggghts: dem check/run must not run it in the user's folder."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "log.liggghts").write_text("my hour-long run\n")
    assert liggghts_version(os.environ["INFILLJOINT_LIGGGHTS"]) == "LIGGGHTS-PUBLIC 3.8.0"
    assert (tmp_path / "log.liggghts").read_text() == "my hour-long run\n"
    cwd = fake.read_text().split()[0]
    assert Path(cwd) != tmp_path


# ------------------------------------------------------- arguments first

@pytest.mark.parametrize("args,field", [(["--jobs", "0"], "--jobs"), (["--jobs", "-2"], "--jobs"),
                                        (["--np", "0"], "--np"), (["--only", "bogus", "--resume"], "bogus"),
                                        (["--only", "cnl_sigma05"], "--only"), (["--particles", "3"], "n_particles"),
                                        (["--set", "seed=x"], "seed"), (["--set", "nonsense=1"], "nonsense")])
def test_bad_arguments_refused_before_any_work(fake, tmp_path, capsys, args, field):
    out = tmp_path / "out"
    assert _run(args, out) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and field in err, err
    assert not out.exists()                     # nothing written
    assert not fake.exists()                    # LIGGGHTS never started


@pytest.mark.usefixtures("fake")
def test_full_run_on_the_stand_in(tmp_path):
    out = tmp_path / "out"
    assert _run(["--jobs", "2"], out) == 0
    index = json.loads((out / "index.json").read_text())
    assert {e["kind"] for e in index} == {"CTD", "CND", "CNL", "CNS"}
    assert json.loads((out / "work" / "sample.json").read_text())["seed"] == 1
    # branch restarts of this run are cleaned up, the sample's stay
    assert sorted(p.name for p in (out / "work").glob("*.restart")) == ["released.restart", "virgin.restart"]


def test_existing_output_not_replaced_and_own_restart_kept(fake, tmp_path, capsys):
    """dem run --out EXISTING: refused (nothing deleted); with --force the outputs are
    replaced but a restart file the user put in OUT/work stays."""
    out = tmp_path / "out"
    (out / "work").mkdir(parents=True)
    (out / "index.json").write_text("[]")
    mine = out / "work" / "mine.restart"
    mine.write_text("my restart")
    assert _run([], out) == 2
    assert "index.json" in capsys.readouterr().err
    assert (out / "index.json").read_text() == "[]" and mine.exists() and not fake.exists()
    assert _run(["--force"], out) == 0
    assert mine.read_text() == "my restart"
    assert json.loads((out / "index.json").read_text())


@pytest.mark.usefixtures("fake")
def test_resume_refuses_other_sample_settings(tmp_path, capsys):
    out = tmp_path / "out"
    assert _run([], out) == 0
    meta_before = (out / "metadata.json").read_text()
    capsys.readouterr()
    assert _run(["--resume", "--seed", "99"], out) == 2
    err = capsys.readouterr().err
    assert "seed" in err and "99" in err
    assert _run(["--resume", "--particles", "123"], out) == 2
    assert (out / "metadata.json").read_text() == meta_before   # nothing recorded
    assert _run(["--resume"], out) == 0                          # the same settings: fine
    assert _run(["--resume", "--only", "cns_sigma05_K20"], out) == 0
    # a partial re-run mixes with the legs already there: every setting must match
    assert _run(["--resume", "--only", "cns_sigma05_K20", "--set", "gamma_max=2.0"], out) == 2
    assert "gamma_max" in capsys.readouterr().err


def test_only_on_a_run_stopped_before_its_outputs(fake, tmp_path):
    """An ensemble seed stopped midway (its sample recorded in work/sample.json,
    no metadata.json yet): `--resume --only` runs just the named branch, keeps
    the finished virgin CTD, and collects no leg of a branch that was stopped
    (its raw file is not a leg)."""
    out = tmp_path / "out"
    assert _run(["--keep-work"], out) == 0
    for f in out.iterdir():          # as if stopped in cnl_sigma01: no output written yet
        if f.is_file():
            f.unlink()
    scr = out / "work" / "br_cnl_sigma01.screen"
    scr.write_text(scr.read_text().replace("LEGEND cnl_sigma01:0", "PROGRESS"))
    fake.unlink()
    assert _run(["--resume", "--only", "cns_sigma05_K20", "--keep-work"], out) == 0
    assert _branches_run(fake) == ["br_cns_sigma05_K20.in"]
    files = {e["file"] for e in json.loads((out / "index.json").read_text())}
    assert "cns_sigma05_K20.csv" in files and "ctd_virgin_load.csv" in files
    assert "cnl_sigma01.csv" not in files and not (out / "cnl_sigma01.csv").exists()
    # the sample's settings are still checked
    assert (out / "metadata.json").unlink() is None
    assert _run(["--resume", "--only", "cns_sigma05_K20", "--seed", "99"], out) == 2


def _branches_run(calls: Path) -> list:
    """Names of the branch drivers LIGGGHTS was started on, in order."""
    return [m for line in calls.read_text().splitlines()
            for m in line.split() if m.startswith("br_") and m.endswith(".in")]


def test_resume_keeps_finished_branches_with_the_same_driver(fake, tmp_path, capsys):
    """A killed run resumed: the branches it finished with the same settings are
    reused (not re-run), the unfinished and the changed ones run again."""
    out = tmp_path / "out"
    assert _run(["--keep-work"], out) == 0
    first = _branches_run(fake)
    assert "br_virgin.in" in first and "br_cnl_sigma01.in" in first and "br_cnl_sigma05.in" in first
    csv = (out / "cnl_sigma01.csv").read_text()
    # the run was killed in the middle of cnl_sigma01: its end marker never came
    scr = out / "work" / "br_cnl_sigma01.screen"
    scr.write_text(scr.read_text().replace("LEGEND cnl_sigma01:0", "PROGRESS"))
    fake.unlink()
    assert _run(["--resume", "--keep-work"], out) == 0
    assert _branches_run(fake) == ["br_cnl_sigma01.in"]
    assert (out / "cnl_sigma01.csv").read_text() == csv
    # a faster shear above low_stress_MPa, the low-stress speed held: the
    # virgin CTD (at a fraction of the 1 MPa speed) and the 1 MPa shears are kept
    fake.unlink()
    assert _run(["--resume", "--keep-work", "--set", "inertial_number=3e-3",
                 "--set", "inertial_number_low=2e-3"], out) == 0
    rerun = _branches_run(fake)
    assert "br_virgin.in" not in rerun and "br_cnd_sigma01.in" not in rerun
    assert "br_cnd_sigma05.in" in rerun and "br_ratecheck_cnl_sigma05_half.in" in rerun
    # a CTD after the 5 MPa shear has the same driver but starts from the
    # re-run shear's new restart: it runs again too
    assert "br_cnl_sigma05.in" in rerun and "br_ctd_after_cnl_sigma05_gamma0.5.in" in rerun
    assert "reusing the finished branch" in capsys.readouterr().out


@pytest.mark.usefixtures("fake")
def test_metadata_records_how_the_sample_was_prepared(tmp_path):
    """A sample compacted under MPI is another sample: metadata.json says whether
    the run prepared its sample or reused one, and with how many processes it
    was prepared (None for a sample recorded before the count was)."""
    out = tmp_path / "out"

    def preparation():
        return json.loads((out / "metadata.json").read_text())["preparation"]

    assert _run(["--keep-work"], out) == 0
    assert preparation() == {"reused": False, "mpi_processes": 1}
    assert _run(["--resume", "--keep-work"], out) == 0
    assert preparation() == {"reused": True, "mpi_processes": 1}
    record = out / "work" / "sample.json"
    record.write_text(json.dumps({k: v for k, v in json.loads(record.read_text()).items()
                                  if k != "mpi_processes"}))
    assert _run(["--resume", "--keep-work"], out) == 0
    assert preparation() == {"reused": True, "mpi_processes": None}


def test_resume_follows_the_deck_contents_not_its_path(fake, tmp_path, monkeypatch):
    """A run resumed from another checkout (the same deck files elsewhere)
    reuses its branches; a changed deck file re-runs every branch."""
    import shutil

    from infilljoint.dem.liggghts import deck_dir

    decks = [tmp_path / "checkout_a" / "dem", tmp_path / "checkout_b" / "dem"]
    for d in decks:
        shutil.copytree(deck_dir(), d)
    out = tmp_path / "out"
    monkeypatch.setenv("INFILLJOINT_DEM_DECK", str(decks[0]))
    assert _run(["--keep-work"], out) == 0
    n_branches = len(_branches_run(fake))
    fake.unlink()
    monkeypatch.setenv("INFILLJOINT_DEM_DECK", str(decks[1]))
    assert _run(["--resume", "--keep-work"], out) == 0
    assert _branches_run(fake) == []
    fake.unlink()
    with (decks[1] / "leg_shear.in").open("a") as f:
        f.write("# an edit\n")
    assert _run(["--resume", "--keep-work"], out) == 0
    assert len(_branches_run(fake)) == n_branches


def test_gouge_impedance_gains_refuse_a_missing_solid_fraction(fake, tmp_path, capsys):
    """servo_load_kpz needs the released cell's solid fraction: without it the
    run stops before the legs, naming the file, instead of guessing one."""
    out = tmp_path / "out"
    assert _run(["--keep-work"], out) == 0
    scr = out / "work" / "prepare_driver.screen"
    scr.write_text("".join(line for line in scr.read_text().splitlines(keepends=True)
                           if "release_relaxed" not in line))
    fake.unlink()
    capsys.readouterr()
    assert _run(["--resume", "--keep-work", "--set", "servo_load_kpz=1"], out) == 2
    err = capsys.readouterr().err
    assert "prepare_driver.screen" in err and "solid fraction" in err
    assert not fake.exists() or "br_" not in fake.read_text()   # no leg started


def test_low_stress_inertial_number_sets_the_low_stress_and_ctd_speeds():
    from infilljoint.dem.config import derived
    from infilljoint.dem.plan import build_plan

    base = Config.smoke_config()
    slow = Config.smoke_config(inertial_number_low=0.5 * base.inertial_number)
    v = [build_plan(c, derived(c), 0.01, 1.0)[1] for c in (base, slow)]
    assert v[1]["v_shear"]["1"] == pytest.approx(0.5 * v[0]["v_shear"]["1"], rel=1e-14)
    assert v[1]["v_shear"]["5"] == v[0]["v_shear"]["5"]
    assert v[1]["v_comp"] == pytest.approx(0.5 * v[0]["v_comp"], rel=1e-14)


# ---------------------------------------------------------------- collect

@pytest.mark.usefixtures("fake")
def test_collect_rebuilds_and_refuses_a_non_run_folder(tmp_path, capsys):
    out = tmp_path / "out"
    assert _run([], out) == 0
    index = json.loads((out / "index.json").read_text())
    csv = (out / "cnl_sigma05.csv").read_text()
    (out / "cnl_sigma05.csv").write_text("edited")
    assert dem_main(["collect", "--out", str(out)]) == 0      # was: NameError only_branches
    assert json.loads((out / "index.json").read_text()) == index
    assert (out / "cnl_sigma05.csv").read_text() == csv       # rebuilt from OUT/work
    # files of the plan that the old index does not list are not the run's: only with --force
    (out / "index.json").unlink()
    assert dem_main(["collect", "--out", str(out)]) == 2
    assert dem_main(["collect", "--out", str(out), "--force"]) == 0
    empty = tmp_path / "empty"
    empty.mkdir()
    capsys.readouterr()
    assert dem_main(["collect", "--out", str(empty)]) == 2    # was: a traceback
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "metadata.json" in err


def test_config_from_metadata_round_trip():
    c = Config.smoke_config(seed=7)
    from dataclasses import asdict

    d = json.loads(json.dumps(asdict(c)))
    assert Config.from_dict(d, "x") == c


def test_missing_liggghts_is_one_line_and_writes_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.delenv("INFILLJOINT_LIGGGHTS", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    out = tmp_path / "out"
    assert _run([], out) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "apt-get install -y liggghts" in err
    assert not out.exists()
