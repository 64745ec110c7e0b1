"""docs/errata.md is the one errata list, and everything cites it.

Once every ``ERRATA n`` pointed to a document outside the
repository while ``docs/errata.md`` had its own, colliding numbering 1-14.
These tests pin: one numbering 1..N, a packaged copy identical to the doc,
every citation resolvable, no mention of the outside document, and a report
whose appendix "Errata cited" lists exactly the entries it cites.
"""

from __future__ import annotations

import fnmatch
import os
import re
import tomllib
from html import unescape
from importlib import resources
from pathlib import Path

import pytest

import pamleg
from pamleg.report import figures as figures_mod
from pamleg.report import reproduce
from pamleg.report import writer as writer_mod
from pamleg.report.errata import (
    Erratum,
    add_errata_appendix,
    cited_numbers,
    errata,
    errata_appendix,
    parse_errata,
)

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "errata.md"
PACKAGED = ROOT / "src" / "pamleg" / "data" / "errata.md"

# Split so that this file does not mention what it looks for.
OUTSIDE = ("../" + "shared", "shared" + "/reference", "ERRATA" + ".md")
SKIP_DIRS = {"__pycache__", "pamleg-out", "build", "dist"}


def _repo_files() -> list[Path]:
    """Every file of the checkout but tool folders (.git, .venv, caches, build output)."""
    out = []
    for top, dirs, files in os.walk(ROOT):
        dirs[:] = [d for d in dirs if not (d.startswith(".") or d in SKIP_DIRS
                                           or d.endswith(".egg-info"))]
        out += [Path(top, f) for f in files if f != ".git"]
    return sorted(out)


def _text(p: Path) -> str | None:
    try:
        return p.read_text("utf-8")
    except UnicodeDecodeError:
        return None


# ------------------------------------------------------------------ the list itself

def test_numbering_is_one_to_n_without_gaps_or_duplicates():
    heads = [int(n) for n in re.findall(r"^## (\d+)\. ", DOC.read_text("utf-8"), re.MULTILINE)]
    assert heads == list(range(1, len(heads) + 1))
    assert len(heads) >= 23  # 1-9: the paper's main errata; 10-23: found implementing it
    assert list(errata()) == heads
    assert all(e.title and e.text for e in errata().values())


def test_packaged_copy_is_the_doc_byte_for_byte():
    """The report reads the package's copy; it must be docs/errata.md itself."""
    doc = DOC.read_bytes()
    assert PACKAGED.read_bytes() == doc, "copy docs/errata.md to src/pamleg/data/errata.md"
    assert resources.files("pamleg").joinpath("data/errata.md").read_bytes() == doc


def test_packaged_copy_is_package_data():
    """An installed pamleg (not only an editable one) has the list for its report."""
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))
    patterns = cfg["tool"]["setuptools"]["package-data"]["pamleg"]
    assert any(fnmatch.fnmatch("data/errata.md", pat) for pat in patterns)


def test_doc_stands_alone():
    text = DOC.read_text("utf-8")
    assert not [s for s in OUTSIDE if s in text]
    assert "docs/errata.md" in text and "src/pamleg/data/errata.md" in text


# ------------------------------------------------------------------ citations

def test_every_cited_item_exists():
    """Every ERRATA n in the package (code, --help texts, shipped leg files), the README,
    docs/, examples/, benchmarks/ and tests/ is an item of docs/errata.md."""
    places = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    for sub, pattern in (("src/pamleg", "*.py"), ("src/pamleg/data", "*.toml"),
                         ("examples", "*"), ("benchmarks", "*"), ("tests", "*.py")):
        places += sorted(p for p in (ROOT / sub).rglob(pattern)
                         if p.is_file() and "__pycache__" not in p.parts)
    have = set(errata())
    bad, n_cited = [], 0
    for p in places:
        text = _text(p)
        if text is None:
            continue
        cited = cited_numbers(text)
        n_cited += len(cited)
        bad += [f"{p.relative_to(ROOT)}: ERRATA {n}" for n in sorted(cited - have)]
    assert not bad
    assert n_cited > 50  # the scan did read the citing files
    for name in ("reference_leg.toml", "biarticular_leg.toml", "antagonistic_leg.toml"):
        assert cited_numbers((ROOT / "src/pamleg/data" / name).read_text("utf-8"))


def test_no_file_mentions_the_outside_document():
    found = []
    for p in _repo_files():
        text = _text(p)
        if text is not None:
            found += [f"{p.relative_to(ROOT)}: {s}" for s in OUTSIDE if s in text]
    assert not found


@pytest.mark.parametrize(("text", "numbers"), [
    ("(ERRATA 6)", {6}),
    ("ERRATA 3 and 4 generalised, ERRATA 23", {3, 4, 23}),
    ("ERRATA 1, 2 and 12; ERRATA\n7", {1, 2, 7, 12}),
    ("ERRATA n means item n; errata 5; XERRATA 5", set()),
])
def test_cited_numbers(text, numbers):
    assert cited_numbers(text) == numbers


def test_parse_refuses_a_duplicate_number():
    with pytest.raises(ValueError, match="entry 2 appears twice"):
        parse_errata("# List\n\n## 1. One\na\n\n## 2. Two\nb\n\n## 2. Again\nc\n")


# ------------------------------------------------------------------ the appendix

ITEMS = parse_errata(
    "# Test list\n\nIntro, not an item.\n\n"
    "## 1. First `K_q` & <more>\nText with `a < b` and **bold**, see ERRATA 3.\n\n"
    "Second paragraph.\n\n"
    "## 2. Second\n- one\n  continued\n- two *em*\n\nAfter the list.\n\n"
    "## 3. Third\nCites ERRATA 1 back.\n")


def test_appendix_is_the_cited_items_and_those_they_cite():
    page = "<html><body><p>See ERRATA 1.</p></body></html>\n"
    out = add_errata_appendix(page, ITEMS)
    assert out.startswith("<html><body><p>See ERRATA 1.</p>")
    assert out.endswith("</body></html>\n")
    assert re.findall(r'<section id="errata-(\d+)">', out) == ["1", "3"]  # 3 cited by 1
    assert "<h3>ERRATA 1. First <code>K_q</code> &amp; &lt;more&gt;</h3>" in out
    assert ("<p>Text with <code>a &lt; b</code> and <strong>bold</strong>, see ERRATA 3.</p>"
            "<p>Second paragraph.</p>") in out
    two = errata_appendix([2], ITEMS)
    assert "<ul><li>one continued</li><li>two <em>em</em></li></ul><p>After the list.</p>" in two


def test_appendix_refuses_an_unknown_number_and_is_absent_without_citations():
    missing = 10 ** 6
    with pytest.raises(ValueError, match=f"no item {missing}"):
        add_errata_appendix(f"<body>ERRATA {missing}</body>", ITEMS)
    page = "<body>nothing cited</body>"
    assert add_errata_appendix(page, ITEMS) == page
    with pytest.raises(ValueError, match="no </body>"):
        add_errata_appendix("<p>ERRATA 1</p>", ITEMS)


def _stub_render(art):
    """Rendering is not under test here; skipping it keeps this build at a few seconds."""
    return {f"{art.name}.png": b"\x89PNG", f"{art.name}.svg": b"<svg/>",
            f"{art.name}.csv": b"x\n"}


@pytest.mark.slow
def test_report_appendix_lists_exactly_the_cited_numbers(tmp_path, monkeypatch):
    """A light in-process ``reproduce``: every section's text, figures not rendered."""
    monkeypatch.setattr(figures_mod, "BUILDERS", ("_fig11_landing_postures",))
    monkeypatch.setattr(writer_mod, "render_artifact", _stub_render)
    reproduce(pamleg.reference_leg(), tmp_path, n_values=11, n_grid=101)
    html = (tmp_path / "report.html").read_text("utf-8")
    head = '<h2 id="errata">Errata cited</h2>'
    assert html.count(head) == 1
    body, appendix = html.split(head)
    assert appendix.endswith("</body></html>\n")
    cited = cited_numbers(body)
    assert {2, 4, 5, 6, 7} <= cited  # centroid, stiffness, ellipse, coupling, loaded foot
    # the cited items and, in turn, those their own text cites: the page stands alone
    want, todo = set(), set(cited)
    while todo:
        n = todo.pop()
        want.add(n)
        todo |= cited_numbers(errata()[n].title + errata()[n].text) - want
    listed = [int(n) for n in re.findall(r'<section id="errata-(\d+)">', appendix)]
    assert listed == sorted(want)
    assert cited_numbers(html) == want
    sections = dict(re.findall(r'<section id="errata-(\d+)">(.*?)</section>', appendix))
    for n in listed:
        e: Erratum = errata()[n]
        shown = re.sub(r"\s+", "", unescape(re.sub(r"<[^>]+>", "", sections[str(n)])))
        text = re.sub(r"[`*]|^- ", "", f"ERRATA {n}. {e.title}\n{e.text}", flags=re.MULTILINE)
        assert shown == re.sub(r"\s+", "", text), n  # the title and the whole text
