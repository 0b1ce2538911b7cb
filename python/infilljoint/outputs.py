"""The rule of every command for its inputs and outputs: it writes only where
it was told to, never into what it reads, never replaces a file it did not
create in this run unless forced, never writes through a symbolic link, and
refuses (exit code 2) with one line naming the file, the field and the rule
before any long work starts. Every output file is written by `atomic_output`
(a temporary file beside it, then a rename), so a failed or interrupted
command leaves no partial file; inside `staged()` the renames of a whole set
wait for its end. Pure Python (the DEM tools use it)."""
from __future__ import annotations

import argparse
import contextlib
import math
import os
import tempfile
from pathlib import Path
from typing import Iterable, Mapping

from .signals import signals_deferred


def is_number(v) -> bool:
    """A finite real number as a file gives it (JSON, TOML): bool is not one, nor a string."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


class Refusal(ValueError):
    """A refused argument or input file: one line naming the file (or
    option), the field and the rule; the command exits with code 2."""


def check_folder(folder, what: str = "--out") -> Path:
    """A folder the command may write into: an existing folder, or one that
    can be created (its nearest existing ancestor is a writable folder)."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise Refusal(f"{folder}: {what} must be a folder, this is a file")
    anc = folder
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir() or not os.access(anc, os.W_OK | os.X_OK):
        raise Refusal(f"{folder}: {what}: cannot write in {anc} (not a writable folder)")
    return folder


def taken(path) -> bool:
    """Something is at path: a file, a folder or a symbolic link (a dangling
    one too, for which `Path.exists()` is False).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    bool

    Examples
    --------
    >>> taken("/")
    True
    """
    return os.path.lexists(path)


def check_new(files: Iterable, force: bool, what: str = "--out") -> list:
    """The files a command is about to write: their folders must be usable
    and none may exist already unless `force` (a command replaces only what
    it created in the same run). A symbolic link at an output name, even a
    dangling one, is refused too: it is never written through (with `force`
    the link itself is replaced, its target stays). Returns them as Paths."""
    files = [Path(f) for f in files]
    for f in files:
        check_folder(f.parent, what)
        if f.is_symlink():
            if not force:
                raise Refusal(f"{f}: {what}: is a symbolic link (to {f.readlink()}); not written through "
                              "(--force replaces the link itself, never its target)")
        elif f.is_dir():
            raise Refusal(f"{f}: {what}: a folder is in the way of an output file")
        elif f.exists() and not force:
            raise Refusal(f"{f}: {what}: exists and would be replaced; this command does not replace "
                          "files it did not create (--force replaces them)")
    return files


def _paths(v) -> list:
    return [] if v is None else [v] if isinstance(v, (str, os.PathLike)) else list(v)


def check_apart(out, inputs: Mapping[str, object], what: str = "--out") -> None:
    """Refuses outputs that would land on what the command reads, --force or
    not: an output (a folder or a file) equal to or inside an input folder,
    or equal to an input file.

    Parameters
    ----------
    out : path or mapping
        The output folder or file; or option -> path (None: not written this time).
    inputs : mapping
        Name of each input, as the refusal calls it ("--dem", "the run file")
        -> its path, a list of paths, or None (not read this time).
    what : str
        The option `out` comes from, when `out` is one path.

    Raises
    ------
    Refusal
        One line naming the output, the input and the rule.

    Examples
    --------
    >>> check_apart("out/paper", {"--dem": "data/dem"})          # apart: nothing raised
    >>> check_apart("data/dem/paper", {"--dem": "data/dem"})     # doctest: +SKIP
    Refusal: data/dem/paper: --out: inside --dem data/dem, an input of this command; ...
    """
    outs = out.items() if isinstance(out, Mapping) else [(what, out)]
    for opt, given in outs:
        for o in _paths(given):
            ro = Path(o).resolve()
            for name, ins in inputs.items():
                for i in _paths(ins):
                    ri = Path(i).resolve()
                    if ro == ri:
                        raise Refusal(f"{o}: {opt}: is {name} {i} itself, an input of this command: never "
                                      f"written, --force or not (give another {opt})")
                    if ri.is_dir() and ri in ro.parents:
                        raise Refusal(f"{o}: {opt}: inside {name} {i}, an input of this command: an output "
                                      f"never goes into an input, --force or not (give another {opt})")


def _umask() -> int:
    m = os.umask(0o022)
    os.umask(m)
    return m


_STAGES: list = []    # the open staged() sets, innermost last: [(temporary, final), ...]


def _discard(tmp: Path) -> None:
    with contextlib.suppress(FileNotFoundError):
        tmp.unlink()


@contextlib.contextmanager
def staged():
    """Within: the files written by atomic_output become visible together at
    the end (each temporary renamed to its name, the terminal's signals held
    until the last rename); on any exception, a signal included, none is and
    every temporary is removed: a set of outputs is written whole or not at
    all. Nested sets commit at their own end.

    Raises
    ------
    OSError
        A rename failed (the temporaries not renamed are removed).

    Examples
    --------
    >>> with staged():                                     # doctest: +SKIP
    ...     with atomic_output("out/a.csv") as t: t.write_text("a")
    ...     with atomic_output("out/b.csv") as t: t.write_text("b")
    """
    _STAGES.append([])
    try:
        yield
    except BaseException:
        for tmp, _ in _STAGES.pop():
            _discard(tmp)
        raise
    todo = _STAGES.pop()
    with signals_deferred():   # a Ctrl-C now waits for the last rename: the set is whole either way
        try:
            while todo:
                Path(todo[0][0]).replace(todo[0][1])
                todo.pop(0)
        finally:          # a rename that failed: the temporaries not renamed go
            for tmp, _ in todo:
                _discard(tmp)


@contextlib.contextmanager
def atomic_output(path):
    """The one way an output file is written: yields a temporary path in the
    same folder (same extension: savefig reads the format from it); when the
    block ends without error the temporary is renamed to `path` (os.replace:
    a link at `path` is replaced, never written through), or, inside
    `staged()`, at the end of that set. On an error the temporary is removed
    and an OSError names `path`. Claim the files first (check_new): this
    helper replaces whatever is at `path`.

    Parameters
    ----------
    path : str or Path
        The output file; its folder is created if missing.

    Yields
    ------
    Path
        The temporary file to write (it exists, empty, mode as a new file's).

    Raises
    ------
    OSError
        Writing failed (a full disk: errno 28); the message names `path`.

    Examples
    --------
    >>> with atomic_output("out/summary.json") as tmp:   # doctest: +SKIP
    ...     tmp.write_text("{}")
    """
    path = Path(path)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}")
        os.close(fd)
        tmp = Path(name)
        tmp.chmod(0o666 & ~_umask())
        yield tmp
        if _STAGES:
            _STAGES[-1].append((tmp, path))
        else:
            tmp.replace(path)
    except OSError as e:
        if tmp is not None:
            _discard(tmp)
        raise OSError(e.errno, f"{path}: cannot write it: {e.strerror or e}") from None
    except BaseException:
        if tmp is not None:
            _discard(tmp)
        raise


def write_text(path, text: str) -> Path:
    """Writes `text` to the output file `path` through atomic_output (the
    short form for a text output: JSON, Markdown, CSV, a data file).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> write_text(d / "a.json", "{}").read_text()
    '{}'
    """
    with atomic_output(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def require_input(path, what: str, folder: bool | None = None) -> Path:
    """An input that must exist: a folder (folder=True), a file (False) or either (None)."""
    path = Path(path)
    if not path.exists():
        raise Refusal(f"{path}: {what}: no such {'folder' if folder else 'file' if folder is False else 'file or folder'}")
    if folder is True and not path.is_dir():
        raise Refusal(f"{path}: {what}: must be a folder")
    if folder is False and path.is_dir():
        raise Refusal(f"{path}: {what}: must be a file, this is a folder")
    return path


class Parser(argparse.ArgumentParser):
    """argparse with its refusals on one line (exit code 2, as every refusal)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: refused: {message} (see --help)\n")
