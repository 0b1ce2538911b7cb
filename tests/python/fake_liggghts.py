"""A stand-in for LIGGGHTS in the runner's tests: it reads the driver files
the runner writes and writes what the deck would (screen lines, restart
files, raw leg files with plausible rows), in a fraction of a second.

Behaviour switches (environment):
  FAKE_FAIL=NAME        a driver whose absolute path contains NAME prints an ERROR line and exits 1
                        (with FAKE_SLEEP too, once a sleeper has written its pid here)
  FAKE_SLEEP=NAME       a driver whose name contains NAME writes <driver>.pid (its pid and its
                        child's; under mpirun <driver>.pid.<rank>) and sleeps in a child process
                        for 120 s
  FAKE_STDERR_KB=N      every run first writes N kB to stderr
  FAKE_CALLS=FILE       every call appends its working folder and arguments to FILE
`-h` prints a version banner and, like LIGGGHTS, truncates ./log.liggghts.
"""
import os
import re
import subprocess
import sys
import time
from pathlib import Path


def variables(text):
    v = {}
    for m in re.finditer(r"^variable (\S+) (?:string|equal) (\S+)$", text, re.M):
        v[m.group(1)] = m.group(2)
    return v


def raw_rows(kind, p, n=30, g0=0.0, u0=0.0):
    """Start row (4 columns), samples (5 columns), end row (4 columns), SI; a
    leg starts at gamma g0, closure u0, where the branch's previous leg stopped."""
    rows = []
    for i in range(n + 1):
        t = i / n
        if kind == "ctd":
            stop = float(p["sig_stop"])
            target = stop if stop > 0 else 2e6
            sig = 1e4 + t * (target - 1e4) if float(p["dir"]) > 0 else target * (1 - t) + 1e4
            rows.append((g0, u0 + float(p["dir"]) * 1e-4 * t, 1e3 * t, sig))
        else:
            g = g0 + (float(p["gam_stop"]) - g0) * t
            sig0 = float(p["sig0"])
            rows.append((g, u0 - 2e-5 * t, 0.5 * sig0 * (1 - 2.718281828 ** (-t * 5)), sig0))
    out = [" ".join(f"{x:.9g}" for x in rows[0])]
    out += [" ".join(f"{x:.9g}" for x in r) + f" {float(p.get('sig0', 0.0)):.9g}" for r in rows[1:-1]]
    out.append(" ".join(f"{x:.9g}" for x in rows[-1]))
    return "\n".join(out) + "\n"


def main(argv):
    calls = os.environ.get("FAKE_CALLS")
    if calls:
        with Path(calls).open("a") as f:
            f.write(f"{Path.cwd()} {' '.join(argv)}\n")
    kb = int(os.environ.get("FAKE_STDERR_KB", "0"))
    if kb:
        for _ in range(kb):
            sys.stderr.write("x" * 1023 + "\n")
        sys.stderr.flush()
    if "-h" in argv:
        Path("log.liggghts").write_text("")
        print("LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, fake)")
        return 0
    driver = Path(argv[argv.index("-in") + 1])
    screen = Path(argv[argv.index("-screen") + 1])
    with screen.open("w") as scr:
        return _respond(driver, driver.read_text(), scr)


def _wait_for_sleeper(timeout=20.0):
    """With FAKE_SLEEP as well, a failing driver fails only once a sleeper has written its pid
    here (or after `timeout`): it fails while the sleeper runs, whichever started first."""
    name = os.environ.get("FAKE_SLEEP")
    t0 = time.monotonic()
    while name and not any(f.read_text().strip() for f in Path().glob(f"*{name}*.pid*")):
        if time.monotonic() - t0 > timeout:
            return
        time.sleep(0.02)


def _respond(driver, text, scr):
    """What LIGGGHTS would do with the driver `driver` (its text `text`), the screen output to `scr`."""
    if os.environ.get("FAKE_FAIL") and os.environ["FAKE_FAIL"] in str(driver.absolute()):
        _wait_for_sleeper()
        scr.write("ERROR: fake failure\n")
        return 1
    if os.environ.get("FAKE_SLEEP") and os.environ["FAKE_SLEEP"] in driver.name:
        child = subprocess.Popen(["sleep", "120"])
        rank = os.environ.get("OMPI_COMM_WORLD_RANK")
        Path(f"{driver.stem}.pid" + (f".{rank}" if rank else "")).write_text(f"{os.getpid()} {child.pid}\n")
        child.wait()
        return 0
    v = variables(text)
    if "prepare.in" in text:
        Path(v["released_file"]).write_text("restart")
        scr.write("PROGRESS compaction_relaxed p=1000000 phi=0.62\nPROGRESS release_relaxed p=10000 phi=0.6\n")
    elif "plates.in" in text:
        Path(v["restart_file"]).write_text("restart")
        scr.write("STATE xc=0.005 yc=0.014 ycbot=0.001 lx=0.01 lz=0.01 ngouge=400 ntop=50 nbot=50\n")
    else:  # a branch: legs in order, each a block of variables and an include
        blocks = re.split(r"^include \S+/(leg_ctd|leg_shear|servo_filter)\.in$", text, flags=re.M)
        g0 = u0 = 0.0
        for body, kind in zip(blocks[0::2], blocks[1::2]):
            p = variables(body)
            rows = raw_rows("ctd" if kind == "leg_ctd" else "shear", p, g0=g0, u0=u0)
            Path(p["raw_file"]).write_text(rows)
            g0, u0 = (float(x) for x in rows.splitlines()[-1].split()[:2])
            scr.write(f"LEGEND {p['leg']}\n")
        for m in re.finditer(r"^write_restart (\S+)$", text, re.M):
            Path(m.group(1)).write_text("restart")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
