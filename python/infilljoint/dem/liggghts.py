"""LIGGGHTS itself: finding the executable and the deck, its version, and
running it (one process per driver file, several at a time).

The runner owns its processes: each LIGGGHTS (or mpirun) runs in its own
process group with stdout/stderr going to files (a pipe read only at exit
deadlocks once its buffer fills); every group still running is terminated
when a run fails, on SIGHUP/SIGINT/SIGTERM and at interpreter exit. Nothing runs in
the user's current folder."""

from __future__ import annotations

import atexit
import hashlib
import contextlib
import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path

from ..signals import exit_at_once, signals_deferred, stop_on_signals

INSTALL_HINT = ("LIGGGHTS: not found (INFILLJOINT_LIGGGHTS, or liggghts / lmp_auto on PATH); on Debian/Ubuntu: "
                "sudo apt-get install -y liggghts openmpi-bin (LIGGGHTS-PUBLIC 3.8.0)")
POLL_S = 0.5            # how often running jobs are polled
TERM_GRACE_S = 5.0      # SIGTERM, then SIGKILL after this


def find_liggghts():
    return os.environ.get("INFILLJOINT_LIGGGHTS") or shutil.which("liggghts") \
        or shutil.which("lmp_auto")


def _probe(cmd) -> str:
    """stdout of a short informational run (`liggghts -h`, `mpirun --version`),
    in a scratch folder: LIGGGHTS writes log.liggghts into its working folder."""
    try:
        with tempfile.TemporaryDirectory(prefix="infilljoint_probe_") as td:
            return subprocess.run(cmd, cwd=td, stdin=subprocess.DEVNULL, capture_output=True,
                                  text=True, timeout=30, check=False).stdout
    except (OSError, subprocess.SubprocessError):
        return ""


def liggghts_version(exe):
    out = _probe([exe, "-h"])
    m = re.search(r"LIGGGHTS \(Version ([^)]*)\)", out) or \
        re.search(r"(LIGGGHTS-PUBLIC [0-9.]+)", out)
    if m:
        return m.group(1).split(",")[0].strip()
    return "unknown"


def deck_dir():
    """The dem/ folder with the .in files (repo checkout or env override)."""
    env = os.environ.get("INFILLJOINT_DEM_DECK")
    if env:
        return Path(env).resolve()
    here = Path(__file__).resolve()
    for parent in here.parents:
        cand = parent / "dem" / "prepare.in"
        if cand.exists():
            return cand.parent
    raise FileNotFoundError(
        "cannot find the deck folder dem/ (set INFILLJOINT_DEM_DECK)")


#: deck files that only the drivers of an opt-in setting include: not in the
#: deck's digest (adding or editing one leaves the other drivers, and so the
#: branches `--resume` reuses, unchanged); a driver including one carries its
#: digest (`deck_digest(deck, (name,))`) in a variable of its own
OPTIONAL_DECK_FILES = ("damping.in", "servo_filter.in")


def deck_digest(deck: Path, files=None) -> str:
    """A digest of the deck's .in files (names and contents), but the optional
    ones, or of the named `files`: the drivers carry it, so `--resume` reuses
    a branch only if the deck it ran is the same, wherever the checkout lies."""
    names = files if files is not None else sorted(
        f.name for f in Path(deck).glob("*.in") if f.name not in OPTIONAL_DECK_FILES)
    h = hashlib.sha256()
    for name in names:
        h.update(name.encode() + b"\0" + (Path(deck) / name).read_bytes() + b"\0")
    return h.hexdigest()[:16]


class LiggghtsError(RuntimeError):
    pass


# ---------------------------------------------------------------- processes
_LIVE: set = set()      # Popen objects of the process groups still running


def _terminate(proc) -> None:
    """Ends the process group of proc: SIGTERM, then SIGKILL after TERM_GRACE_S."""
    if proc.poll() is None:
        for sig in (signal.SIGTERM, signal.SIGKILL):
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, sig)
            try:
                proc.wait(TERM_GRACE_S)
                break
            except subprocess.TimeoutExpired:
                continue
    # the group may hold children of a process that already exited
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)
    _LIVE.discard(proc)


def terminate_all() -> None:
    """Terminates every LIGGGHTS process group this runner started and that still runs."""
    for proc in list(_LIVE):
        _terminate(proc)


atexit.register(terminate_all)


@contextlib.contextmanager
def owned_processes():
    """Within: SIGHUP, SIGINT and SIGTERM raise signals.Stopped (exit code
    128 + the signal), so the run unwinds; on leaving, for any reason, every
    process group still running is terminated. In a pool worker
    (`own_worker`) a signal ends the groups and the worker at once."""
    try:
        with stop_on_signals():
            yield
    finally:
        terminate_all()


def own_worker() -> None:
    """Initializer of a pool worker that runs LIGGGHTS: a signal (from the
    terminal's Ctrl-C to the whole group, or from the main process ending
    its pool) terminates the worker's process groups, then the worker.

    Examples
    --------
    >>> ProcessPoolExecutor(max_workers=2, initializer=own_worker)   # doctest: +SKIP
    """
    exit_at_once(terminate_all)


def _mpirun_command(np_procs: int) -> list:
    mpirun = shutil.which("mpirun") or shutil.which("mpiexec")
    if not mpirun:
        raise LiggghtsError("mpirun not found (apt-get install openmpi-bin)")
    extra = []
    ver = _probe([mpirun, "--version"])
    if "Open MPI" in ver or "OpenRTE" in ver:
        extra = ["--oversubscribe"]
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            extra.append("--allow-run-as-root")   # containers, CI
    return [mpirun] + extra + ["-np", str(np_procs)]


def run_liggghts(exe, driver: Path, workdir: Path, np_procs: int, label: str, quiet=False):
    """Starts LIGGGHTS on driver in workdir, in its own process group, with
    its screen, log, stdout and stderr in files next to the driver."""
    screen = workdir / f"{driver.stem}.screen"
    log = workdir / f"{driver.stem}.log"
    stdout, stderr = workdir / f"{driver.stem}.stdout", workdir / f"{driver.stem}.stderr"
    for stale in (screen, log, stdout, stderr):   # progress must not read an old screen;
        stale.unlink(missing_ok=True)             # a link left there is not written through
    cmd = [exe, "-in", driver.name, "-log", log.name, "-screen", screen.name]
    if np_procs > 1:
        cmd = _mpirun_command(np_procs) + cmd
    t0 = time.time()
    # deferred: a signal between the start and _LIVE.add would leave this group running
    with signals_deferred(), Path(stdout).open("w") as out, Path(stderr).open("w") as err:
        proc = subprocess.Popen(cmd, cwd=workdir, stdin=subprocess.DEVNULL, stdout=out,
                                stderr=err, start_new_session=True)
        _LIVE.add(proc)
    return Job(proc, screen, stderr, label, t0, quiet)


def _tail(path: Path, n: int) -> str:
    """The last n bytes of a text file, stripped ("" if it does not exist)."""
    if not path.exists():
        return ""
    with path.open("rb") as f:
        f.seek(max(path.stat().st_size - n, 0))
        return f.read().decode(errors="replace").strip()


class Job:
    """One running LIGGGHTS: progress from its screen file, failure from its
    screen's ERROR line, else its exit code and the tail of its stderr file."""

    def __init__(self, proc, screen, stderr, label, t0, quiet):
        self.proc, self.screen, self.stderr, self.label, self.t0 = proc, screen, stderr, label, t0
        self.quiet = quiet
        self.pos = 0
        self.last_print = 0.0
        self.last_line = ""

    def poll(self):
        self._read()
        rc = self.proc.poll()
        if rc is None:
            return None
        self._read()
        _LIVE.discard(self.proc)
        text = self.screen.read_text(errors="replace") if self.screen.exists() else ""
        m = re.search(r"^ERROR.*$", text, re.M)
        if rc != 0 or m:
            msg = m.group(0) if m else (_tail(self.stderr, 2000) or f"exit code {rc}")
            raise LiggghtsError(f"{self.label}: LIGGGHTS failed: {msg} "
                                f"(see {self.screen} and {self.stderr.name})")
        return time.time() - self.t0

    def _read(self):
        if not self.screen.exists():
            return
        with self.screen.open(errors="replace") as f:
            f.seek(self.pos)
            chunk = f.read()
            self.pos = f.tell()
        for line in chunk.splitlines():
            if line.startswith(("PHASE", "LEGSTART", "LEGEND")):
                if not self.quiet:
                    print(f"[{self.label}] {line}", flush=True)
            elif line.startswith("PROGRESS"):
                self.last_line = line
        now = time.time()
        if self.last_line and now - self.last_print > 20 and not self.quiet:
            self.last_print = now
            print(f"[{self.label}] {self._pct(self.last_line)}", flush=True)

    @staticmethod
    def _pct(line):
        m = re.search(r"PROGRESS (\S+) gamma=(\S+) target=(\S+)", line)
        if m:
            g, t = float(m.group(2)), float(m.group(3))
            return f"{m.group(1)}: gamma {g * 1e3:.3f} / {t * 1e3:.3f} mm " \
                   f"({100 * g / t if t else 0:.0f}%)"
        m = re.search(r"PROGRESS (\S+) sigma=(\S+) target=(\S+)", line)
        if m:
            s, t = float(m.group(2)), float(m.group(3))
            return f"{m.group(1)}: sigma {s / 1e6:.3f} -> {t / 1e6:.3f} MPa"
        return line[len("PROGRESS "):]




def run_jobs(exe, jobs, work: Path, np_procs: int, parallel: int, quiet: bool, times: dict):
    """Runs the drivers `jobs` = [(name, driver, after)], at most `parallel`
    at a time; a job starts when the job named `after` (if it is one of
    these) has finished. Wall times go into `times`. If one fails (or on
    SIGINT/SIGTERM) the others still running are terminated before the
    error propagates."""
    if parallel < 1:
        raise ValueError(f"parallel jobs must be >= 1, got {parallel}")
    names = {name for name, _, _ in jobs}
    done, running, pending = set(), {}, list(jobs)
    try:
        while pending or running:
            for job in list(pending):
                name, driver, after = job
                if len(running) >= parallel:
                    break
                if after is None or after not in names or after in done:
                    pending.remove(job)
                    running[name] = run_liggghts(exe, driver, work, np_procs, name, quiet=quiet)
            for name, j in list(running.items()):
                wt = j.poll()
                if wt is not None:
                    times[name] = wt
                    done.add(name)
                    del running[name]
                    print(f"[{name}] finished in {wt:.0f} s "
                          f"({len(done)}/{len(jobs)} branches)", flush=True)
            if running:
                time.sleep(POLL_S)
    finally:
        for j in running.values():
            _terminate(j.proc)


def wait(job) -> float:
    """Waits for one job (its wall time); terminated if waiting is interrupted."""
    try:
        while (wt := job.poll()) is None:
            time.sleep(POLL_S)
        return wt
    finally:
        _terminate(job.proc)
