"""The report page as a reader opens it: no sideways scroll, no tracker words, README in step.

One light in-process ``reproduce`` (two paper figures, a small landing grid,
every section's text) is shared by the module.  Its PNGs are plain grey
images of each figure's size at 96 dpi: the page lays a figure out from its
``width``/``height`` attributes, its aspect and the CSS, not from what it
shows.  The page is opened in headless Chromium (Debian's ``chromium`` via
Playwright, as ``tests/server/test_browser.py`` does) with the page's own
policies untouched."""

from __future__ import annotations

import html as html_lib
import re
import shutil
import struct
import zlib
from pathlib import Path

import pytest

import pamleg
from pamleg.io.legfile import SHIPPED_LEGS
from pamleg.report import figures as figures_mod
from pamleg.report import html as html_mod
from pamleg.report import writer as writer_mod
from pamleg.studies import jump_evidence as dyn_mod

ROOT = Path(__file__).resolve().parents[2]
TINY = {"n_values": 11, "n_grid": 101}
#: Words of a task tracker, not of the product: "<task> 10", "<point> 4", "#12", "<tkt>"
#: (each word built from pieces so that the check of every tracked file,
#: tests/system/test_tracker_words.py, does not find it here).
_TASK, _POINT, _TICKET = "iss" + "ue", "it" + "em", "tick" + "et"
TRACKER_WORDS = re.compile(rf"\b(?:{_TASK}s?|{_POINT}s?)\s+\d+|(?<![&\w])#\d+\b|\b{_TICKET}s?\b",
                           re.I)
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
#: Flags for a root user on a closed network (no sandbox, no background traffic).
CHROMIUM_FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update",
                  "--disable-sync"]


def _grey_png(width: int, height: int) -> bytes:
    """A valid grey PNG of `width` x `height` pixels (it compresses to almost nothing)."""
    def chunk(kind: bytes, body: bytes) -> bytes:
        return (struct.pack(">I", len(body)) + kind + body
                + struct.pack(">I", zlib.crc32(kind + body)))
    raw = zlib.compress((b"\x00" + b"\xe0" * width) * height)
    return (b"\x89PNG\r\n\x1a\n"
            + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0))
            + chunk(b"IDAT", raw) + chunk(b"IEND", b""))


def _render(art) -> dict[str, bytes]:  # noqa: ANN001
    """The figure's files without drawing them: a PNG of the figure's aspect at 96 dpi."""
    w, h = (round(v * figures_mod.CSS_PX_PER_IN) for v in art.figure.get_size_inches())
    return {f"{art.name}.png": _grey_png(w, h), f"{art.name}.svg": b"<svg/>",
            f"{art.name}.csv": b"x\n"}


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Path:
    """report.html of a light reproduce on the reference leg (every section present)."""
    out = tmp_path_factory.mktemp("page") / "out"
    real = dyn_mod.compute_dynamics
    with pytest.MonkeyPatch.context() as mp:
        # fig10 fills the column, fig11 is narrower: both kinds of figure
        mp.setattr(figures_mod, "BUILDERS", ("_fig10_ratios", "_fig11_landing_postures"))
        mp.setattr(writer_mod, "render_artifact", _render)
        mp.setattr(writer_mod, "compute_dynamics",
                   lambda leg, takeoff: real(leg, theta_e_deg=(60.0, 90.0),
                                             scales=(1.0, dyn_mod.CARRY_SCALE),
                                             takeoff=takeoff))
        writer_mod.reproduce(pamleg.reference_leg(), out, **TINY)
    return out / "report.html"


def _text(page: str) -> str:
    """The words a reader sees: no style sheet, no images, no tags, entities decoded."""
    page = re.sub(r"<style>.*?</style>", " ", page, flags=re.S)
    page = re.sub(r'src="data:[^"]*"', "", page)
    return html_lib.unescape(re.sub(r"<[^>]+>", " ", page))


# --------------------------------------------------------------------------- words


def _tracker_hits(name: str, text: str) -> list[str]:
    return [f"{name}: ...{text[max(0, m.start() - 50):m.end() + 30]!r}"
            for m in TRACKER_WORDS.finditer(text)]


def test_the_tracker_pattern_finds_what_it_should():
    found = [m.group(0) for m in TRACKER_WORDS.finditer(
        f"as in {_TASK} 10, {_POINT} 4; see #12 or the {_TICKET}; not &#39; nor ERRATA 17 "
        "nor 1e-9")]
    assert found == [f"{_TASK} 10", f"{_POINT} 4", "#12", _TICKET]


def test_no_tracker_words_in_the_report(report):
    """The product speaks of itself: the report cited a tracker's task and its numbered
    point, words that a reader cannot follow.  README, docs and every other tracked
    file are checked by tests/system/test_tracker_words.py."""
    hits = _tracker_hits("report.html", _text(report.read_text("utf-8")))
    assert not hits, "\n".join(hits)


def test_the_report_names_the_leg_not_a_placeholder(report):
    """Regression: the header and the stopped runs printed '<reference leg>'."""
    text = _text(report.read_text("utf-8"))
    assert "<reference leg>" not in text
    assert re.search(r"Leg:\s+reference \(built-in\)\s*\.", text)
    assert html_mod.leg_label("<biarticular leg>") == "biarticular (built-in)"
    assert html_mod.leg_label("legs/my_leg.toml") == "legs/my_leg.toml"
    assert html_mod.leg_label("<dict>") == "<dict>"


def test_run_sentences_start_with_a_capital(report):
    """Regression: "settled never.  the foot left the ground ..." in the Dynamics list."""
    items = re.findall(r"<li><strong>\w+, \w+</strong>: (.*?)</li>", report.read_text("utf-8"))
    assert items
    for item in items:
        for sentence in re.split(r"(?<=\.)\s{2}", html_lib.unescape(item)):
            assert sentence[:1].isupper() and sentence.endswith("."), item
    assert "settled never" not in report.read_text("utf-8")
    for item in items:  # each thing said once
        parts = [p.strip() for p in re.split(r"[.;]\s", html_lib.unescape(item)) if p.strip()]
        assert not [p for p in parts if "never settled" in p][1:], item


def test_readme_lists_every_shipped_leg(run_pamleg):
    """Regression: README named three shipped legs where `pamleg leg --list` shows four."""
    listed = run_pamleg("leg", "--list")
    assert listed.returncode == 0, listed.stderr
    shown = listed.stdout.split()
    assert sorted(shown) == sorted(SHIPPED_LEGS)
    readme = (ROOT / "README.md").read_text("utf-8")
    m = re.search(r"`pamleg leg --list` names the shipped\s+legs:(.*?)`pamleg leg NAME`",
                  readme, re.S)
    assert m, "README's paragraph on the shipped legs"
    named = [n for n in re.findall(r"`([a-z0-9_-]+)`", m[1]) if n in SHIPPED_LEGS]
    assert sorted(named) == sorted(shown)


def test_readme_states_no_file_count_that_drifts():
    """Regression: README said reproduce writes 70 files when it wrote 82.  The folder's
    manifest lists what a run wrote; README states no count that goes stale."""
    readme = (ROOT / "README.md").read_text("utf-8")
    assert not re.search(r"\b\d+\s+files\b", readme)


# --------------------------------------------------------------------------- browser


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip("playwright.sync_api", reason="the [test] extra installs it")
    if not Path(CHROMIUM).exists():
        pytest.fail("Debian's chromium is not installed: `make test` installs it "
                    "(apt-get install chromium)")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS)
        yield b
        b.close()


def _layout(browser, report: Path, width: int, shot: Path) -> dict:  # noqa: ANN001
    page = browser.new_page(viewport={"width": width, "height": 900})  # CSP untouched
    try:
        page.goto(report.as_uri())
        page.screenshot(path=str(shot), full_page=False)
        return page.evaluate("""() => {
            const root = document.documentElement;
            const boxes = [...document.querySelectorAll('.wide')].map(
                e => [e.scrollWidth, e.clientWidth]);
            const imgs = [...document.querySelectorAll('figure img')].map(
                e => [e.getBoundingClientRect().width, e.getBoundingClientRect().height,
                      Number(e.getAttribute('width')), Number(e.getAttribute('height')),
                      e.parentElement.getBoundingClientRect().width]);
            return {scroll: root.scrollWidth, client: root.clientWidth, boxes, imgs};
        }""")
    finally:
        page.close()


@pytest.mark.browser
@pytest.mark.parametrize("width", [700, 1400])
def test_the_page_never_scrolls_sideways(browser, report, width, tmp_path):
    """Regression: at 700 px the figures and the claims table scrolled sideways.

    Neither the page nor any table's box is wider than the window; a figure
    is at its natural size where it fits and scaled to the column (aspect
    kept) where it does not."""
    got = _layout(browser, report, width, tmp_path / f"report-{width}.png")
    assert got["scroll"] <= got["client"], got["scroll"]
    wide = [b for b in got["boxes"] if b[0] > b[1] + 1]
    assert not wide, wide
    assert got["imgs"]
    for w, h, w_attr, h_attr, column in got["imgs"]:
        assert w <= column + 0.5
        assert w == pytest.approx(min(w_attr, column), abs=1.0)
        border = 2.0  # the 1 px frame on each side (box-sizing: border-box)
        assert h - border == pytest.approx((w - border) * h_attr / w_attr, abs=1.0)
