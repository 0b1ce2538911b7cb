"""The manual's checks that need no Sphinx (tools/docs.sh builds it with -W):
the Python reference lists every public name, the C header documents every
function's status codes and what a failure leaves unchanged, and the user
pages hold no team history (issue numbers, commits of this repository, the
team's shared notes); the dated records live in docs/notes/."""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

import infilljoint as ij

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
HEADER = ROOT / "cpp" / "include" / "infilljoint.h"
STATUS_LIST = ROOT / "cpp" / "include" / "infilljoint" / "status_list.h"


def user_pages() -> list[Path]:
    """Every Markdown page of the manual but the team's records (docs/notes)
    and the generated tables beside the figures (docs/img)."""
    return sorted(p for p in DOCS.rglob("*.md") if not p.relative_to(DOCS).parts[0] in ("notes", "img", "_build"))


def test_python_reference_lists_every_public_name():
    text = (DOCS / "reference" / "python.md").read_text()
    block = re.search(r"\.\. autosummary::\n(?:\s+:\w+:.*\n)*\n((?:   \S+\n)+)", text)
    assert block, "docs/reference/python.md: no autosummary block"
    listed = block.group(1).split()
    assert sorted(listed) == sorted(ij.__all__)
    assert len(listed) == len(set(listed))
    for name in ij.__all__:  # and each is documented on the page, not only listed
        assert re.search(rf"\.\. auto(class|function):: infilljoint\.{name}\b", text), name


def _declarations(header: str):
    """(name, return type, the comment right above it or None) per IJ_API function."""
    out = []
    for m in re.finditer(r"IJ_API\s+([^;(]*?)\b(ij_\w+)\s*\(", header):
        before = header[: m.start()].rstrip()
        comment = before[before.rfind("/*"):] if before.endswith("*/") else None
        out.append((m.group(2), m.group(1).strip(), comment))
    return out


def test_header_documents_every_function():
    """Each function has a comment; each returning a status names its codes
    (real ones) and says what a failure leaves unchanged."""
    header = HEADER.read_text()
    codes = set(re.findall(r"X\((IJ_\w+),", STATUS_LIST.read_text()))
    decls = _declarations(header)
    assert len(decls) >= 26
    for name, ret, comment in decls:
        assert comment, f"{name}: no comment above it in infilljoint.h"
        if ret == "int":
            assert "Returns" in comment, name
            assert re.search(r"unchanged|Changes nothing|as ij_\w+", comment), name
        named = set(re.findall(r"\bIJ_(?:E_\w+|OK)\b", comment)) - {"IJ_E_"}
        assert named <= codes, (name, named - codes)
    assert _declarations("/* x */\nIJ_API int ij_a(void);\nIJ_API int ij_b(void);")[1][2] is None  # the check can fail


def _commits_named(text: str) -> list[str]:
    """Hex words of 7-40 characters that are commits of this repository."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        return []
    words = set(re.findall(r"\b[0-9a-f]{7,40}\b", text))  # an abbreviated hash may be all digits
    found = []
    for w in sorted(words):
        r = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--verify", "--quiet", f"{w}^{{commit}}"],
                           capture_output=True, text=True, check=False)
        if r.returncode == 0:
            found.append(w)
    return found


HISTORY = re.compile(r"\bissues? #?\d+|shared/notes|\bcommit(?:ted)? in\b", re.I)


@pytest.mark.parametrize("page", user_pages(), ids=lambda p: str(p.relative_to(DOCS)))
def test_user_page_holds_no_history(page):
    text = page.read_text()
    hits = [m.group() for m in HISTORY.finditer(text)]
    assert hits == [], f"{page.relative_to(ROOT)}: {hits[:5]} (team records go to docs/notes/)"
    assert _commits_named(text) == [], page.relative_to(ROOT)


def test_history_check_can_fail():
    assert HISTORY.search("as measured in issue 9, item 3")
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short=7", "HEAD"], capture_output=True, text=True,
                          check=False)
    if head.returncode == 0:
        assert _commits_named(f"see {head.stdout.strip()}") == [head.stdout.strip()]


WORK_BOUNDS = re.compile(r"#define (IJ_(?:STEP|CNS|EXTENDED)_EVALUATIONS) (\d+)")


def _bounds_stated(text: str) -> dict[str, set[int]]:
    """Every figure written right before a work bound's macro ('N (`IJ_..._EVALUATIONS`)'), by macro."""
    out: dict[str, set[int]] = {}
    for m in re.finditer(r"(\d[\d,]*)\s*\(?\s*`?(IJ_(?:STEP|CNS|EXTENDED)_EVALUATIONS)`?", text):
        out.setdefault(m.group(2), set()).add(int(m.group(1).replace(",", "")))
    return out


def test_work_bounds_have_one_source():
    """The header's macros are the bounds; the manual states the same figures
    (the macros' comments name no figure of their own)."""
    macros = {name: int(v) for name, v in WORK_BOUNDS.findall(HEADER.read_text())}
    assert set(macros) == {"IJ_STEP_EVALUATIONS", "IJ_CNS_EVALUATIONS", "IJ_EXTENDED_EVALUATIONS"}
    stated = _bounds_stated((DOCS / "stability.md").read_text())
    assert set(stated) == set(macros), "docs/stability.md: every work bound with its macro"
    for name, values in stated.items():
        assert values == {macros[name]}, (name, values, macros[name])
    comments = re.sub(r"#define IJ_\w+_EVALUATIONS \d+", "", HEADER.read_text())
    assert _bounds_stated(comments) == {}, "infilljoint.h: a figure beside a macro's name (state it once, in the #define)"
    assert _bounds_stated("45,000 (`IJ_STEP_EVALUATIONS`)") == {"IJ_STEP_EVALUATIONS": {45000}}  # the check can fail
