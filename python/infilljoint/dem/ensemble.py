"""`infilljoint dem ensemble`: one deck, several seeds, each seed's `dem run`
one task on Dask distributed, and the seed mean and spread of every leg.

Layout of the ensemble folder DIR:

* ``settings.toml``: the settings every seed runs with (its ``seed`` is
  replaced by each seed's), ``metadata.json``: ``seeds`` (those in the mean),
  ``seeds_failed``, per-seed wall times and exit codes, the grids;
* ``seedS/``: seed S's `dem run` folder, kept (resumed with ``--resume``);
  ``logs/seedS.log`` its output;
* one CSV per leg held by every seed in the mean: the seed mean on a common
  control grid (``gamma_mm,u_mm,tau_MPa,sigma_MPa``) and the sample standard
  deviation beside each (``*_std``), and ``index.json`` (the first seed's
  entries, start values of the mean).

The grid: the control (u for CTD, gamma for the shears) moved from each seed's
own start by the same increments, up to the smallest span; a reversal leg
(gamma goes back) on the gamma distance travelled. Each seed's run is a
subprocess of its task, in its own session, ended (SIGTERM to `dem run`,
which ends its LIGGGHTS) when the ensemble is interrupted (INT, TERM, HUP) or
its task's worker dies. No compiled core.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
import uuid
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from ..data import REVERSAL_PREFIX, load_path
from ..outputs import Refusal, check_folder, write_text
from ..paths import STD_SUFFIX, read_path
from ..signals import Stopped, stop_on_signals
from .collect import CSV_HEADER
from .config import SETTINGS_FILE, Config, derived, read_settings, settings_text
from .plan import build_plan

QUANTITIES = ("gamma", "u", "tau", "sigma")
STD_HEADER = ",".join(h + STD_SUFFIX for h in CSV_HEADER.split(","))   # what paths.read_std reads
GENERATOR = "infilljoint.dem ensemble"
#: seconds between progress lines while no seed finishes
PROGRESS_S = 60.0
#: seconds a seed's `dem run` gets to end its LIGGGHTS after SIGTERM before SIGKILL
TERM_GRACE_S = 30.0

# the seed run dies with the worker thread that started it (Linux: prctl
# PR_SET_PDEATHSIG = 1, kept across exec); elsewhere the stop event alone ends it
_EXEC_WITH_PDEATHSIG = ("import ctypes, os, signal, sys\n"
                        "with __import__('contextlib').suppress(Exception):\n"
                        "    ctypes.CDLL(None).prctl(1, signal.SIGTERM)\n"
                        "os.execvp(sys.argv[1], sys.argv[1:])\n")


def parse_seeds(text: str) -> list:
    """Seeds from ``"1-8"``, ``"1,3,5"`` or ``"1-4,7"``.

    Parameters
    ----------
    text : str
        Ranges (inclusive) and single seeds, comma-separated, each >= 0.

    Returns
    -------
    list of int
        The seeds, sorted, each once.

    Raises
    ------
    Refusal
        Anything else, naming the bad item.

    Examples
    --------
    >>> parse_seeds("1-3,7")
    [1, 2, 3, 7]
    """
    seeds = set()
    for item in text.split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", item)
        if not m or (m.group(2) is not None and int(m.group(2)) < int(m.group(1))):
            raise Refusal(f"--seeds {text}: {item!r}: seeds >= 0 as A-B (A <= B) or single numbers, comma-separated")
        seeds.update(range(int(m.group(1)), int(m.group(2) or m.group(1)) + 1))
    if len(seeds) < 2:
        raise Refusal(f"--seeds {text}: an ensemble needs at least 2 seeds, got {sorted(seeds)}")
    return sorted(seeds)


def plan_files(cfg: Config) -> set:
    """The CSV files a complete `dem run` with cfg writes."""
    return {leg.name + ".csv" for b in build_plan(cfg, derived(cfg), 1.0, 1.0)[0] for leg in b.legs}


def seed_finished(folder: Path, cfg: Config) -> bool:
    """True if folder holds a complete `dem run` of cfg: its settings.toml
    records cfg and its index lists every file of the plan."""
    try:
        got, _ = read_settings(folder / SETTINGS_FILE)
        files = {e["file"] for e in json.loads((folder / "index.json").read_text())}
    except (Refusal, OSError, ValueError, TypeError, KeyError):
        return False
    return got == cfg and (folder / "metadata.json").is_file() and plan_files(cfg) <= files


def other_settings(folder: Path, cfg: Config) -> str | None:
    """Why folder holds a run that is not cfg's (its settings differ), or None
    (no run there, or one of cfg, finished or not): an ensemble's task never
    replaces a run of other settings."""
    for f in (folder / SETTINGS_FILE, folder / "metadata.json"):
        if f.is_file():
            try:
                got = read_settings(f)[0]
            except Refusal as e:
                return f"{e}; not replaced"
            diff = _first_difference(got, cfg)
            return None if diff is None else (f"{f}: {diff[0]}: the run there used {diff[1]!r}, the "
                                              f"ensemble {diff[2]!r}; not replaced (move it, or another --out)")
    return None


def _first_difference(a: Config, b: Config):
    da, db = asdict(a), asdict(b)
    return next(((k, da[k], db[k]) for k in da if da[k] != db[k]), None)


def settings_for(out: Path, config_file, smoke: bool, sets) -> Config:
    """The ensemble's settings: --config FILE, else those of an existing
    ensemble in out (resume), else the defaults (or the smoke deck), then
    --set; refused if out already holds an ensemble of other settings."""
    own = out / SETTINGS_FILE
    if config_file and smoke:
        raise Refusal("--config, --smoke: one or the other (the file holds every setting)")
    if config_file:
        cfg = read_settings(config_file)[0]
    elif own.is_file():
        cfg = read_settings(own)[0]
    else:
        cfg = Config.smoke_config() if smoke else Config()
    for item in sets:
        cfg.set_field(item)
    cfg.check()
    if own.is_file():
        was = read_settings(own)[0]
        diff = _first_difference(was, replace(cfg, seed=was.seed))
        if diff:
            raise Refusal(f"{own}: {diff[0]}: this ensemble was made with {diff[1]!r}, this run asks for "
                          f"{diff[2]!r}; an ensemble holds one deck (another --out for other settings)")
    return cfg


def preflight(out: Path, np_procs: int, jobs: int, workers: int | None) -> None:
    for opt, v in (("--np", np_procs), ("--jobs", jobs), ("--workers", workers if workers is not None else 1)):
        if not isinstance(v, int) or v < 1:
            raise Refusal(f"{opt}: must be an integer >= 1, got {v!r}")
    check_folder(out)
    meta = out / "metadata.json"
    if meta.is_file():
        try:
            ours = json.loads(meta.read_text()).get("generator") == GENERATOR
        except (ValueError, AttributeError):
            ours = False
        if not ours:
            raise Refusal(f"{meta}: --out: holds another command's output, not an ensemble's; not replaced")


# ------------------------------------------------------------------ tasks

def _end(proc: subprocess.Popen) -> None:
    """SIGTERM to the seed run's session (its `dem run` ends its LIGGGHTS), SIGKILL after the grace."""
    for sig, wait in ((signal.SIGTERM, TERM_GRACE_S), (signal.SIGKILL, 5.0)):
        if proc.poll() is not None:
            return
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, sig)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(wait)


def run_seed(cmd: list, log: str, stop: str | None = None) -> dict:
    """A Dask task: runs one seed's `dem run` (cmd) as a subprocess in its own
    session, output to log, until it ends or the Dask Event `stop` is set.

    Parameters
    ----------
    cmd : list of str
        The `dem run` command.
    log : str
        File its stdout and stderr go to (appended).
    stop : str, optional
        Name of a `distributed.Event`; when set, the run is ended.

    Returns
    -------
    dict
        ``rc`` (the run's exit code; 128 + N if ended by signal N), ``wall_s``,
        ``host``.
    """
    t0 = time.time()
    event = None
    if stop:
        from distributed import Event
        event = Event(stop)
    Path(log).parent.mkdir(parents=True, exist_ok=True)
    argv = [sys.executable, "-c", _EXEC_WITH_PDEATHSIG] + list(cmd) if sys.platform.startswith("linux") else cmd
    with Path(log).open("ab") as f:
        proc = subprocess.Popen(argv, stdout=f, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True)
    try:
        while proc.poll() is None:
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(1.0)
            if proc.poll() is None and event is not None and event.is_set():
                _end(proc)
    finally:
        _end(proc)
    rc = proc.returncode
    return {"rc": 128 - rc if rc < 0 else rc, "wall_s": time.time() - t0, "host": os.uname().nodename}


def seed_command(out: Path, seed: int, np_procs: int, jobs: int) -> list:
    """seed's `dem run`: the ensemble's settings with this seed, resumed in out/seedS."""
    return [sys.executable, "-m", "infilljoint.dem", "run", "--config", str(out / SETTINGS_FILE),
            "--seed", str(seed), "--out", str(out / f"seed{seed}"), "--resume",
            "--np", str(np_procs), "--jobs", str(jobs)]


def _last_progress(log: Path) -> str:
    try:
        lines = [x for x in log.read_text(errors="replace").splitlines() if x.strip()]
    except OSError:
        return "starting"
    return lines[-1][:100] if lines else "starting"


# ----------------------------------------------------------- the cluster

@contextlib.contextmanager
def _client(scheduler: str | None, workers: int):
    """A Dask client: of the scheduler at ADDRESS, or of a LocalCluster of
    `workers` single-threaded worker processes."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise Refusal("dem ensemble needs Dask distributed: pip install \"infilljoint[dem]\" "
                      "(or \"dask[distributed]\")") from None
    if scheduler:
        try:
            client = Client(scheduler, timeout="30s")
        except (OSError, TimeoutError, asyncio.TimeoutError) as e:
            raise Refusal(f"--scheduler {scheduler}: no Dask scheduler answers there ({e})") from None
        try:
            yield client
        finally:
            client.close()
        return
    import logging
    # any free port for the scheduler's HTTP server: a second ensemble on the machine must not clash
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.ERROR)
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def _finished(results: dict, futures: dict) -> int:
    """How many of this run's seeds have finished (results also holds the seeds kept from before)."""
    return sum(s in results for s in futures.values())


def run_seeds(client, out: Path, todo: list, np_procs: int, jobs: int, results: dict) -> None:
    """Submits one task per seed in todo and waits, with a progress line per
    finished seed and, every PROGRESS_S, one for the running ones; results[seed]
    gets each task's dict. On Stopped (a signal) the stop event ends every seed run."""
    from distributed import Event, wait
    stop = f"infilljoint-ensemble-stop-{uuid.uuid4().hex}"
    event = Event(stop, client=client)
    futures = {client.submit(run_seed, seed_command(out, s, np_procs, jobs), str(out / "logs" / f"seed{s}.log"),
                             stop, key=f"seed{s}-{uuid.uuid4().hex[:8]}", pure=False): s for s in todo}
    pending = set(futures)
    try:
        while pending:
            try:
                done, pending = wait(pending, timeout=PROGRESS_S, return_when="FIRST_COMPLETED")
            except (TimeoutError, asyncio.TimeoutError):
                done = set()
            for f in done:
                s = futures[f]
                try:
                    results[s] = f.result()
                except Exception as e:  # the task itself failed (its worker died, ...)
                    results[s] = {"rc": None, "error": f"{type(e).__name__}: {e}"}
                r = results[s]
                state = "done" if r.get("rc") == 0 else f"FAILED (exit {r.get('rc')}{', ' + r['error'] if 'error' in r else ''}; see {out / 'logs' / f'seed{s}.log'})"
                print(f"[seed {s}] {state}" + (f" in {r['wall_s']:.0f} s on {r['host']}" if "wall_s" in r else "")
                      + f" ({_finished(results, futures)}/{len(futures)})", flush=True)
            if not done:
                running = ", ".join(f"seed {futures[f]}: {_last_progress(out / 'logs' / f'seed{futures[f]}.log')}"
                                    for f in sorted(pending, key=lambda f: futures[f]))
                print(f"[ensemble] {_finished(results, futures)}/{len(futures)} finished; {running}", flush=True)
    except BaseException:
        event.set()                                   # every task ends its seed run ...
        with contextlib.suppress(Exception):
            wait(list(pending), timeout=TERM_GRACE_S + 10.0)   # ... and returns
        raise


# ------------------------------------------------------------- the mean

def _grid_values(files: list, kind: str, reversal: bool):
    """Each seed's four quantities on the common grid: (n_seeds, n, 4) and the grid."""
    legs, turns = [], []
    for f in files:
        if reversal:
            d = read_path(f)
            s = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(d["gamma"])))])
            legs.append((s, [d[q] for q in QUANTITIES]))
            dg = np.diff(d["gamma"])
            moving = np.flatnonzero(dg != 0)
            turns.append(s[moving[1:][np.sign(dg[moving[1:]]) != np.sign(dg[moving[:-1]])]])
        else:
            p = load_path(f, kind, name=str(f))
            c = p.control
            legs.append((math.copysign(1.0, c[-1] - c[0]) * (c - c[0]), [getattr(p, q) for q in QUANTITIES]))
    span = min(float(x[-1]) for x, _ in legs)
    n = min(len(x) for x, _ in legs)
    grid = np.linspace(0.0, span, n)
    if turns and len({len(t) for t in turns}) == 1:
        # the turning points on the grid (their mean distance): a reversal's extremes are not cut
        grid = np.union1d(grid, np.mean(turns, axis=0)[np.mean(turns, axis=0) < span])
    vals = np.array([[np.interp(grid, x, q) for q in qs] for x, qs in legs])      # (seeds, 4, n)
    return np.transpose(vals, (0, 2, 1)), grid


def write_mean(out: Path, seeds: list) -> list:
    """The seed mean and spread of every leg all `seeds` hold (out/seedS),
    one CSV each, and index.json; returns the index entries."""
    index0 = json.loads((out / f"seed{seeds[0]}" / "index.json").read_text())
    held = set.intersection(*({e["file"] for e in json.loads((out / f"seed{s}" / "index.json").read_text())}
                              for s in seeds))
    index = []
    for e in index0:
        if e["file"] not in held:
            continue
        V, _ = _grid_values([out / f"seed{s}" / e["file"] for s in seeds], e["kind"],
                            e["file"].startswith(REVERSAL_PREFIX))
        mean, std = V.mean(axis=0), V.std(axis=0, ddof=1)
        write_text(out / e["file"], f"{CSV_HEADER},{STD_HEADER}\n" + "".join(
            ",".join(f"{x + 0.0:.6g}" for x in list(m) + list(s)) + "\n" for m, s in zip(mean, std)))
        entry = dict(e, rows=int(len(mean)), sigma0_MPa=round(float(mean[0, 3]), 6),
                     gamma0_mm=round(float(mean[0, 0]), 6), u0_mm=round(float(mean[0, 1]), 6),
                     tau0_MPa=round(float(mean[0, 2]), 6))
        if "sigma_target_MPa" in e:
            entry["sigma_target_MPa"] = entry["sigma0_MPa"]
        index.append(entry)
    write_text(out / "index.json", json.dumps(index, indent=1))
    return index


# ------------------------------------------------------------------ main

def ensemble(seeds_text: str, out, *, scheduler=None, np_procs=1, jobs=1,  # noqa: PLR0913  (dem ensemble's options)
             workers=None, config=None, smoke=False, sets=()) -> int:
    """Runs the seeds (those not finished yet) and writes the mean.

    Parameters
    ----------
    seeds_text : str
        Seeds, e.g. ``"1-8"`` (`parse_seeds`).
    out : str or Path
        The ensemble folder.
    scheduler : str, optional
        Address of a running Dask scheduler; default a LocalCluster.
    np_procs, jobs : int
        `dem run`'s ``--np`` and ``--jobs`` of each seed.
    workers : int, optional
        LocalCluster workers (seeds at a time); default cores // (np x jobs).
    config : str or Path, optional
        A settings file (`read_settings`); default the existing ensemble's,
        else the deck's defaults (or the smoke deck with `smoke`).
    sets : sequence of str
        ``FIELD=VALUE`` overrides.

    Returns
    -------
    int
        0 all seeds finished, 1 a seed failed (the others are kept and
        averaged), 128 + N interrupted by signal N.

    Raises
    ------
    Refusal
        A bad argument or an --out holding other settings, before any work.
    """
    out = Path(out).absolute()
    seeds = parse_seeds(seeds_text)
    preflight(out, np_procs, jobs, workers)
    cfg = settings_for(out, config, smoke, sets)
    if workers is None:
        workers = max(1, min(len(seeds), (os.cpu_count() or 1) // (np_procs * jobs)))
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / SETTINGS_FILE, settings_text(
        replace(cfg, seed=seeds[0]), {"np": np_procs, "jobs": jobs},
        "the settings of every seed of this ensemble (infilljoint dem ensemble); seed: each seed's own"))
    t0 = time.time()
    results = _earlier_results(out, cfg, seeds)
    todo = [s for s in seeds if s not in results]
    code = 0
    try:
        with stop_on_signals():
            if todo:
                where = scheduler or f"a LocalCluster of {workers} worker(s)"
                print(f"[ensemble] seeds {', '.join(map(str, todo))} on {where}; np {np_procs}, jobs {jobs}",
                      flush=True)
                with _client(scheduler, workers) as client:
                    run_seeds(client, out, todo, np_procs, jobs, results)
    except Stopped as e:
        print(f"[ensemble] interrupted ({e.name}): the seed runs were ended; the same command resumes",
              file=sys.stderr)
        code = e.code
    ok = [s for s in seeds if results.get(s, {}).get("rc") == 0 and seed_finished(out / f"seed{s}",
                                                                                    replace(cfg, seed=s))]
    failed = [s for s in seeds if s not in ok]
    index = write_mean(out, ok) if len(ok) >= 2 else []
    meta = {"generator": GENERATOR, "seeds": ok, "seeds_failed": failed if code == 0 else [],
            "seeds_unfinished": failed if code else [], "seeds_asked": seeds,
            "settings": SETTINGS_FILE, "seed_folders": {str(s): f"seed{s}" for s in seeds},
            "runs": {str(s): results.get(s, {}) for s in seeds},
            "scheduler": scheduler or f"LocalCluster({workers} workers)",
            "np": np_procs, "jobs": jobs, "wall_time_s": time.time() - t0,
            "grid": "each leg: the control (u for CTD, gamma for shears; for reversal_* the gamma distance "
                    "travelled) moved from each seed's own start by the same increments, up to the smallest "
                    "span, as many points as the shortest seed's rows; *_std: sample standard deviation "
                    "(ddof 1) over the seeds",
            "legs": len(index)}
    write_text(out / "metadata.json", json.dumps(meta, indent=1))
    if len(ok) >= 2:
        print(f"[ensemble] mean and spread of {len(ok)} seeds: {len(index)} legs in {out}", flush=True)
    else:
        print(f"[ensemble] {len(ok)} seed(s) finished: no mean written (it needs 2)", flush=True)
    if code:
        return code
    if failed:
        print(f"[ensemble] failed: seed(s) {', '.join(map(str, failed))}; the others are kept; the same "
              "command re-runs the failed ones", file=sys.stderr)
        return 1
    return 0


def _earlier_results(out: Path, cfg, seeds: list) -> dict:
    """{seed: result} of the seeds not to run: finished earlier with cfg (kept,
    with the record of its run from the ensemble's metadata.json where there
    is one) or holding other settings (failed, rc 2); one line each."""
    try:
        before = json.loads((out / "metadata.json").read_text()).get("runs", {})
    except (OSError, ValueError, AttributeError):
        before = {}
    results = {s: {**(before.get(str(s)) or {}), "rc": 0, "reused": True} for s in seeds
               if seed_finished(out / f"seed{s}", replace(cfg, seed=s))}
    for s in results:
        print(f"[seed {s}] finished earlier: kept ({out / f'seed{s}'})", flush=True)
    for s in seeds:
        other = s not in results and other_settings(out / f"seed{s}", replace(cfg, seed=s))
        if other:
            results[s] = {"rc": 2, "error": other}
            print(f"[seed {s}] FAILED: {other}", flush=True)
    return results
