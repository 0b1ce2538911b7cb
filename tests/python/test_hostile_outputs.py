"""Hostile input to the commands' files (issue 27): an output never lands on an
input (--force or not), never goes through a symbolic link, is written
atomically (a failed or interrupted command leaves no partial file, and its
rerun is not refused), and bounds are refused before the long work. Each test
reproduces a reported defect; seconds, no LIGGGHTS."""
from __future__ import annotations

import errno
import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import infilljoint as ij
from infilljoint import paper
from infilljoint.cli import main
from infilljoint.outputs import Refusal, atomic_output, check_apart, staged
from refusals import refused as _refused

FAST = ["--no-dem", "--no-plots", "--points", "5"]
LEGS = '[[legs]]\nkind = "CNL"\ngamma = 1.0\n'



def _snapshot(folder: Path) -> dict:
    """Every file under folder (relative name -> bytes): what must stay as it was."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _dem_like(folder: Path) -> Path:
    """A data folder a command reads: index.json and one leg."""
    folder.mkdir(parents=True)
    (folder / "index.json").write_text(json.dumps([{"file": "ctd_virgin_load.csv", "kind": "CTD"}]))
    (folder / "ctd_virgin_load.csv").write_text("gamma_mm,u_mm,tau_MPa,sigma_MPa\n0,0,0,0\n0,0.1,0,5\n")
    return folder


# ------------------------------------------------------- outputs apart from inputs

@pytest.mark.parametrize("sub", ["", "paper"])
def test_paper_out_on_or_inside_dem_is_refused_even_with_force(tmp_path, capsys, sub):
    """Was: `paper --out D --dem D --force` replaced D's CTD legs with the relation's, exit 0."""
    d = _dem_like(tmp_path / "D")
    before = _snapshot(d)
    assert main(["paper", "--out", str(d / sub), "--dem", str(d), "--force", "--no-plots", "--points", "5"]) == 2
    _refused(capsys, "--dem", "an input", "--force or not")
    assert _snapshot(d) == before


def test_validate_synthetic_does_not_write_over_a_data_folder_with_force(tmp_path, capsys):
    """Was: `validate DIR --synthetic --force` overwrote DIR's index.json and a leg."""
    d = _dem_like(tmp_path / "D")
    before = _snapshot(d)
    assert main(["validate", str(d), "--synthetic", "--force", "--out", str(tmp_path / "o")]) == 2
    _refused(capsys, str(d), "DATA_DIR", "--force or not")
    assert _snapshot(d) == before
    assert not (tmp_path / "o").exists()


def test_validate_synthetic_may_replace_its_own_earlier_folder(tmp_path, capsys, monkeypatch):
    """--force may replace our own earlier outputs: a synthetic folder passes the guard."""
    from infilljoint import synthetic

    d = tmp_path / "S"
    d.mkdir()
    (d / "index.json").write_text(json.dumps({"source": "synthetic: the relation itself plus noise", "files": []}))

    def reached(folder):
        raise RuntimeError(f"writing {folder}")   # the guard let it through: stop here

    monkeypatch.setattr(synthetic, "synthetic_dataset", reached)
    assert main(["validate", str(d), "--synthetic", "--force", "--out", str(tmp_path / "o")]) == 1
    assert f"writing {d}" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    lambda d: ["validate", str(d), "--out", str(d / "v")],
    lambda d: ["validate", str(d), "--out", str(d)],
    lambda d: ["calibrate", str(d), "--out", str(d)],
])
def test_validate_and_calibrate_never_write_into_their_data(tmp_path, capsys, argv):
    d = _dem_like(tmp_path / "D")
    before = _snapshot(d)
    assert main(argv(d) + ["--force"]) == 2
    _refused(capsys, str(d), "an input")
    assert _snapshot(d) == before


def test_check_apart_rules(tmp_path):
    d = _dem_like(tmp_path / "D")
    f = d / "ctd_virgin_load.csv"
    check_apart(tmp_path / "elsewhere", {"--dem": d})          # apart
    check_apart(tmp_path, {"--dem": d})                         # an input inside the output folder is fine
    check_apart(d / "x", {"--dem": None})                       # not read this time
    check_apart(d / "ctd_virgin_load.csv.bak", {"the input": [f]})
    for out in (d, d / "sub" / "deeper", d / "." / "x"):
        with pytest.raises(Refusal, match="--dem"):
            check_apart(out, {"--dem": d})
    with pytest.raises(Refusal, match="itself"):
        check_apart(tmp_path / "D" / ".." / "D" / "ctd_virgin_load.csv", {"the input": [tmp_path / "x", f]})


# ------------------------------------------------------------------ symbolic links

def test_a_dangling_link_at_an_output_name_is_not_written_through(tmp_path, capsys):
    """Was: exists() is False for a dangling link: written through into its target, no --force."""
    data = tmp_path / "data"
    data.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").symlink_to(data / "new_measurement.csv")
    assert main(["paper", "--out", str(out)] + FAST) == 2
    _refused(capsys, "summary.json", "symbolic link")
    assert not (data / "new_measurement.csv").exists() and list(data.iterdir()) == []
    f = tmp_path / "p.toml"
    f.write_text("[start]\nsigma = 5.0\n" + LEGS)
    (tmp_path / "p.csv").symlink_to(data / "lab.csv")
    assert main(["run", str(f)]) == 2
    _refused(capsys, "p.csv", "symbolic link")
    assert not (data / "lab.csv").exists()


def test_force_replaces_the_link_not_its_target(tmp_path):
    """Was: with --force an existing link was written through, overwriting a data file."""
    data = tmp_path / "data"
    data.mkdir()
    (data / "measured.csv").write_text("measured")
    out = tmp_path / "out"
    out.mkdir()
    link = out / "cnl_sigma05.0.csv"
    link.symlink_to(data / "measured.csv")
    assert main(["paper", "--out", str(out), "--force"] + FAST) == 0
    assert (data / "measured.csv").read_text() == "measured"
    assert not link.is_symlink() and ij.read_path(link)["sigma"][0] == pytest.approx(5.0)


# ------------------------------------------------------------- atomic, whole sets

def _temporaries(folder: Path) -> list:
    return [p.name for p in folder.rglob(".*.tmp*")]


def test_a_failed_write_leaves_nothing_and_names_the_file(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "a.csv").write_text("earlier")
    with pytest.raises(OSError, match=r"a\.csv: cannot write it") as e, atomic_output(out / "a.csv") as tmp:
        tmp.write_text("half")
        raise OSError(errno.ENOSPC, "No space left on device")
    assert e.value.errno == errno.ENOSPC and "[Errno 28]" in str(e.value)
    assert (out / "a.csv").read_text() == "earlier" and _temporaries(out) == []
    with pytest.raises(KeyboardInterrupt), staged():    # a set: all or nothing
        with atomic_output(out / "b.csv") as tmp:
            tmp.write_text("b")
        with atomic_output(out / "a.csv") as tmp:
            tmp.write_text("new")
        raise KeyboardInterrupt
    assert sorted(p.name for p in out.iterdir()) == ["a.csv"] and (out / "a.csv").read_text() == "earlier"
    with staged():
        with atomic_output(out / "b.csv") as tmp:
            tmp.write_text("b")
        assert not (out / "b.csv").exists()             # visible only at the end of the set
    assert (out / "b.csv").read_text() == "b" and _temporaries(out) == []
    assert (out / "b.csv").stat().st_mode & 0o777 == 0o666 & ~_umask()


def test_a_signal_during_the_renames_waits_for_the_whole_set(tmp_path, monkeypatch):
    """Ctrl-C between two renames of a set: the set is completed, then the command stops."""
    from infilljoint.signals import Stopped, stop_on_signals

    real = os.replace

    def replace_then_ctrl_c(a, b):
        real(a, b)
        os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(Stopped) as e, stop_on_signals(), staged():
        for name in ("a.csv", "b.csv"):
            with atomic_output(tmp_path / name) as tmp:
                tmp.write_text(name)
        monkeypatch.setattr(os, "replace", replace_then_ctrl_c)
    monkeypatch.setattr(os, "replace", real)
    assert e.value.code == 128 + signal.SIGINT
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.csv"]


def _umask() -> int:
    m = os.umask(0o022)
    os.umask(m)
    return m


def test_a_full_disk_names_the_file_leaves_no_partial_set_and_the_rerun_runs(tmp_path, capsys, monkeypatch):
    """Was: "refused: [Errno 28]" without the file, after 7 partial files; the rerun refused them."""
    out = tmp_path / "o"
    real, calls = paper.write_path, []

    def disk_full_at_the_eighth(path, *cols):
        calls.append(path)
        if len(calls) == 8:
            with atomic_output(path) as tmp:
                tmp.write_text("gamma_mm,u_mm")             # a partial file, then the disk is full
                raise OSError(errno.ENOSPC, "No space left on device")
        real(path, *cols)

    monkeypatch.setattr(paper, "write_path", disk_full_at_the_eighth)
    assert main(["paper", "--out", str(out)] + FAST) == 2
    err = _refused(capsys, "[Errno 28]", calls[7].name)
    assert "No space left on device" in err
    assert [p for p in out.rglob("*")] == []                # not one of the 7 files written before
    monkeypatch.setattr(paper, "write_path", real)
    assert main(["paper", "--out", str(out)] + FAST) == 0   # the rerun is not refused
    assert len(list(out.glob("*.csv"))) == len(paper.path_names())


@pytest.mark.slow
def test_a_real_write_failure_leaves_no_partial_set(tmp_path):
    """The same with the operating system refusing the write (a file-size limit
    of 20 kB: the CSV files fit, the first figure does not)."""
    pytest.importorskip("matplotlib")
    out = tmp_path / "o"
    code = ("import resource, signal, sys\n"
            "signal.signal(signal.SIGXFSZ, signal.SIG_IGN)\n"
            "resource.setrlimit(resource.RLIMIT_FSIZE, (20000, 20000))\n"
            "from infilljoint.cli import main\n"
            f"sys.exit(main(['paper', '--out', {str(out)!r}, '--no-dem', '--points', '50']))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert r.returncode == 2, r.stderr
    err = r.stderr.strip()
    assert len(err.splitlines()) == 1 and "fig14_cnd.png" in err and f"[Errno {errno.EFBIG}]" in err, err
    assert [p for p in out.rglob("*")] == []
    assert resource.getrlimit(resource.RLIMIT_FSIZE)[0] != 20000      # the limit was the child's only
    assert main(["paper", "--out", str(out), "--no-dem", "--points", "50"]) == 0


def test_sigint_during_paper_is_one_line_and_leaves_nothing(tmp_path):
    """Was: a traceback and a partial set of CSV files."""
    out = tmp_path / "o"
    proc = subprocess.Popen([sys.executable, "-u", "-m", "infilljoint.cli", "paper", "--out", str(out),
                             "--no-dem", "--no-plots", "--points", "20000"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().startswith("[1/2]")        # computing the paths now
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGINT, err
    assert len(err.strip().splitlines()) == 1 and "SIGINT" in err and "Traceback" not in err, err
    assert [p for p in out.rglob("*")] == []


# --------------------------------------------------------------------- bounds

def test_points_are_bounded_before_the_work(tmp_path, capsys):
    """Was: [run] points = 10000000000 a pybind TypeError; paper --points 1e8 4.8 GB after 6 min."""
    f = tmp_path / "p.toml"
    f.write_text("[run]\npoints = 10000000000\n" + LEGS)
    assert main(["run", str(f)]) == 2
    _refused(capsys, "p.toml", "[run] points", "100000")
    t0 = time.perf_counter()
    assert main(["paper", "--out", str(tmp_path / "o"), "--no-dem", "--points", "100000000"]) == 2
    assert time.perf_counter() - t0 < 5.0
    _refused(capsys, "--points", "100000")
    assert not (tmp_path / "o").exists()
    with pytest.raises(ValueError, match="points"):
        ij.drive(ij.Parameters(), ij.CNL(gamma=1.0), start=ij.Joint(ij.Parameters(), sigma=5.0), points=10**10)


def test_run_out_is_taken_from_the_run_files_folder(tmp_path, monkeypatch):
    """Was: [run] out = "x.csv" written into the working folder, not beside the run file."""
    sub = tmp_path / "runs"
    sub.mkdir()
    (sub / "p.toml").write_text('[start]\nsigma = 5.0\n[run]\nout = "x.csv"\npoints = 4\n' + LEGS)
    elsewhere = tmp_path / "cwd"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert main(["run", str(sub / "p.toml")]) == 0
    assert ij.read_path(sub / "x.csv")["sigma"][0] == 5.0
    assert list(elsewhere.iterdir()) == []
