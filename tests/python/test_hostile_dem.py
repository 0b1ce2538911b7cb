"""Hostile input to the DEM commands (issue 27), on the stand-in LIGGGHTS
(fake_liggghts.py): every signal a terminal sends (HUP, INT, TERM) ends the
command and every process it started, pool workers and their LIGGGHTS
included; `dem tune` deletes and replaces nothing it did not create; bad
settings are refused before LIGGGHTS starts. Seconds each."""
from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from infilljoint.dem import main as dem_main
from test_dem_runner import fake  # noqa: F401  (the stand-in fixture)

HERE = Path(__file__).resolve().parent
SIGNALS = [signal.SIGHUP, signal.SIGINT, signal.SIGTERM]


def _signals(*default):
    """Every terminal signal; the ones not in `default` only with -m slow (CI time)."""
    return [pytest.param(s, id=s.name, marks=() if s in default else pytest.mark.slow) for s in SIGNALS]


def _procs() -> list:
    """(pid, ppid, pgrp) of every live process (zombies left out)."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                f = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if f[0] != "Z":
                out.append((int(d.name), int(f[1]), int(f[2])))
    return out


def _pids(files, timeout=30.0) -> list:
    """The pids the stand-in's sleeping runs wrote (each: its own and its child's)."""
    t0 = time.time()
    while not all(f.exists() and f.read_text().endswith("\n") for f in files):
        assert time.time() - t0 < timeout, [str(f) for f in files if not f.exists()]
        time.sleep(0.05)
    return [int(x) for f in files for x in f.read_text().split()]


def _gone(pids, groups, timeout=15.0) -> list:
    """Waits until none of pids and no member of the process groups lives; returns what survives."""
    t0 = time.time()
    while True:
        alive = [p for p, _pp, g in _procs() if p in pids or g in groups]
        if not alive or time.time() - t0 > timeout:
            return alive
        time.sleep(0.1)


_STARTED: list = []     # the commands a test started (each the leader of its own session)


@pytest.fixture(autouse=True)
def _reap(tmp_path):
    """A failing test leaves nothing behind either: the commands it started and
    every process working in its tmp_path (the stand-in's runs) are killed."""
    yield
    for proc in _STARTED:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    _STARTED.clear()
    for pid, _pp, g in _procs():
        with contextlib.suppress(OSError):
            if str(Path(f"/proc/{pid}/cwd").readlink()).startswith(str(tmp_path)):
                os.killpg(g, signal.SIGKILL)


def _command(args, env_extra) -> subprocess.Popen:
    """The command in a session of its own (its group is what a terminal's Ctrl-C reaches)."""
    proc = subprocess.Popen([sys.executable, "-m", "infilljoint.dem"] + args, env=dict(os.environ, **env_extra),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True)
    _STARTED.append(proc)
    return proc


def _ended_by(proc, sig, pids, groups, whole_group=False) -> None:
    """Sends sig to the command alone (or to its whole process group, as a terminal
    does); it exits 128 + sig with one line, and nothing it started survives."""
    if whole_group:
        os.killpg(proc.pid, sig)
    else:
        proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 128 + sig, err
    assert len(err.strip().splitlines()) == 1 and signal.Signals(sig).name in err and "Traceback" not in err, err
    assert _gone(pids, groups) == []


# -------------------------------------------------------------------- signals

@pytest.mark.usefixtures("fake")
@pytest.mark.parametrize("sig", _signals(signal.SIGHUP))
def test_dem_run_ends_its_liggghts_on_every_terminal_signal(tmp_path, sig):
    """Was: SIGHUP ended infilljoint (129) while LIGGGHTS (and mpirun's ranks) kept running."""
    out = tmp_path / "out"
    proc = _command(["run", "--smoke", "--quiet", "--out", str(out)], {"FAKE_SLEEP": "br_virgin"})
    pids = _pids([out / "work" / "br_virgin.pid"])
    groups = {os.getpgid(pids[0])}                   # the LIGGGHTS run's own process group
    _ended_by(proc, sig, pids, groups)
    assert not (out / "index.json").exists()


@pytest.mark.slow      # mpirun's start-up: 4-6 s on the shared machine
@pytest.mark.skipif(shutil.which("mpirun") is None, reason="needs mpirun")
@pytest.mark.usefixtures("fake")
def test_sighup_ends_mpirun_and_its_ranks(tmp_path):
    """The reported case: SIGHUP to `dem run --smoke --np 2` left mpirun and both ranks running."""
    out = tmp_path / "out"
    proc = _command(["run", "--smoke", "--quiet", "--np", "2", "--out", str(out)], {"FAKE_SLEEP": "br_virgin"})
    pids = _pids([out / "work" / "br_virgin.pid.0", out / "work" / "br_virgin.pid.1"])
    ppid = {p: pp for p, pp, _g in _procs()}
    mpirun = {ppid[p] for p in pids[::2]}            # the ranks' parent (Open MPI gives each rank a group)
    assert len(mpirun) == 1 and proc.pid not in mpirun, mpirun
    groups = {os.getpgid(p) for p in pids[::2] + list(mpirun)}
    _ended_by(proc, signal.SIGHUP, pids + list(mpirun), groups)


@pytest.mark.usefixtures("fake")
@pytest.mark.parametrize("sig,whole_group", [
    pytest.param(signal.SIGINT, False, id="SIGINT"), pytest.param(signal.SIGTERM, False, id="SIGTERM"),
    pytest.param(signal.SIGHUP, False, id="SIGHUP", marks=pytest.mark.slow),
    pytest.param(signal.SIGINT, True, id="ctrl-c")])   # the terminal's Ctrl-C reaches the workers too
def test_dem_tune_ends_its_pool_workers_and_their_liggghts(fake, tmp_path, sig, whole_group):  # noqa: F811  (the imported fixture)
    """Was: SIGTERM to `dem tune --jobs 2` left both workers and their LIGGGHTS, one
    starting the next run; SIGINT left it blocked in the pool after a traceback."""
    out = tmp_path / "tune"
    proc = _command(["tune", "--out", str(out), "--jobs", "2", "--space", "P_used=0.04;0.1;0.25"],
                    {"FAKE_SLEEP": "prepare"})
    pids = _pids([out / "runs" / k / "work" / "prepare_driver.pid" for k in ("base", "P_used=0.1")])
    workers = [p for p, pp, _g in _procs() if pp == proc.pid]
    assert len(workers) == 2, workers
    groups = {os.getpgid(p) for p in pids[::2]}
    _ended_by(proc, sig, pids + workers, groups, whole_group)
    time.sleep(1.0)                                  # long enough for a worker to start the third run
    calls = fake.read_text()
    assert sum("prepare_driver.in" in line for line in calls.splitlines()) == 2, calls
    assert not (out / "runs" / "P_used=0.25").exists() and not (out / "tune.json").exists()


# ----------------------------------------------------- nothing deleted or replaced

@pytest.mark.usefixtures("fake")
def test_tune_leaves_a_folder_it_did_not_create(tmp_path, monkeypatch, capsys):
    """Was: OUT/runs/base/notes.txt deleted (shutil.rmtree) when LIGGGHTS failed."""
    monkeypatch.setenv("FAKE_FAIL", "prepare")
    out = tmp_path / "T"
    (out / "runs" / "base").mkdir(parents=True)
    (out / "runs" / "base" / "notes.txt").write_text("x")
    assert dem_main(["tune", "--out", str(out), "--space", "P_used=0.04;0.1"]) == 1
    assert (out / "runs" / "base" / "notes.txt").read_text() == "x"
    assert sorted(p.name for p in (out / "runs" / "base").iterdir()) == ["notes.txt"]
    text = capsys.readouterr().out
    assert "runs/base exists and is not a finished run" in text
    # the run this call created and LIGGGHTS failed in stays, with its log, and is named
    assert "fake failure" in (out / "runs" / "P_used=0.1" / "run.log").read_text()
    assert "remove it to run it again" in text


def test_tune_outputs_are_not_replaced_without_force(fake, tmp_path, capsys):  # noqa: F811  (the imported fixture)
    """Was: an existing OUT/tune.md replaced (dem tune had no --force)."""
    out = tmp_path / "T"
    out.mkdir()
    (out / "tune.md").write_text("my notes")
    args = ["tune", "--out", str(out), "--space", "P_used=0.04"]
    assert dem_main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "tune.md" in err and "--force" in err, err
    assert (out / "tune.md").read_text() == "my notes" and not fake.exists()
    assert dem_main(args + ["--force"]) == 0
    assert json.loads((out / "tune.json").read_text())["runs"][0]["key"] == "base"
    assert dem_main(args + ["--force"]) == 0                      # the finished run is reused
    assert json.loads((out / "tune.json").read_text())["runs"][0]["reused"] is True


def test_dem_run_never_writes_through_a_link(fake, tmp_path, capsys):  # noqa: F811  (the imported fixture)
    """A dangling link at OUT/index.json: refused without --force; with it the
    link is replaced, the file it points to never written."""
    data = tmp_path / "data"
    data.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    (out / "index.json").symlink_to(data / "index.json")
    args = ["run", "--smoke", "--quiet", "--jobs", "2", "--out", str(out)]
    assert dem_main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "index.json" in err, err
    assert not fake.exists()
    assert dem_main(args + ["--force"]) == 0
    assert list(data.iterdir()) == [] and not (out / "index.json").is_symlink()
    assert {e["kind"] for e in json.loads((out / "index.json").read_text())} == {"CTD", "CND", "CNL", "CNS"}


# --------------------------------------------------------- refused before work

@pytest.mark.parametrize("args,needle", [
    (["tune", "--jobs", "0"], "--jobs"),
    (["tune", "--particles", "-5"], "n_particles"),
    (["tune", "--particles", "0"], "n_particles"),             # was: 0 taken as "the default"
    (["tune", "--space", "P_used=0.04;nan"], "P_used"),
    (["run", "--smoke", "--set", "gamma_max=nan"], "gamma_max"),  # was: 53 s of LIGGGHTS, then its error
    (["run", "--smoke", "--set", "radii=0.5e-3,inf"], "radii"),
])
def test_bad_settings_refused_before_liggghts(fake, tmp_path, capsys, args, needle):  # noqa: F811  (the imported fixture)
    out = tmp_path / "out"
    assert dem_main(args + ["--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err, err
    assert not out.exists() and not fake.exists()


def test_outputs_never_go_into_the_deck(fake, tmp_path, monkeypatch, capsys):  # noqa: F811  (the imported fixture)
    from infilljoint.dem.liggghts import deck_dir

    deck = tmp_path / "dem"
    shutil.copytree(deck_dir(), deck)
    monkeypatch.setenv("INFILLJOINT_DEM_DECK", str(deck))
    for args in (["run", "--smoke", "--out", str(deck / "out")], ["tune", "--out", str(deck)]):
        assert dem_main(args) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "the deck" in err, err
    assert not (deck / "out").exists() and not fake.exists()


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root may write into a read-only folder")
def test_tune_on_a_read_only_out_is_one_line(fake, tmp_path, capsys):  # noqa: F811  (the imported fixture)
    """Was: a traceback, exit 1."""
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(0o555)
    try:
        assert dem_main(["tune", "--out", str(out)]) == 2
    finally:
        out.chmod(0o755)
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "not a writable folder" in err, err
    assert not fake.exists()


def test_dem_check_wants_a_folder(tmp_path, capsys):
    """Was: `dem check FILE` said "no index.json"."""
    f = tmp_path / "cnl.csv"
    f.write_text("x")
    assert dem_main(["check", str(f)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "cnl.csv" in err and "must be a folder" in err, err
