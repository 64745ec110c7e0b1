"""The page of ``pamleg explore`` in headless Chromium (Debian's ``chromium``, via Playwright).

The page shows what the API answers; these tests check that what it shows
equals what the command line prints for the same inputs, that moving a
slider updates it, that an infeasible sample shows its reason, that a bad
value shows the command's message, and they save screenshots (1280x800 and a
narrow 420x800 window) under the test's temporary folder.
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Iterator

import pytest

sync_api = pytest.importorskip("playwright.sync_api", reason="the [test] extra installs it")

pytestmark = pytest.mark.browser

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
#: Relative rounding of /api/plan-view's numbers (6 significant digits: at most 5e-6).
VIEW_REL = 5e-6
#: Flags for a root user on a closed network (no sandbox, no background traffic).
CHROMIUM_FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update",
                  "--disable-sync"]


@pytest.fixture(scope="module")
def browser(tmp_path_factory) -> Iterator[object]:
    if not shutil.which("chromium") and not shutil.os.path.exists(CHROMIUM):
        pytest.fail("Debian's chromium is not installed: `make test` installs it "
                    "(apt-get install chromium)")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS, timeout=120000)
        yield b
        b.close()


def _open(browser, live, width: int = 1280, height: int = 800):
    # the page's own Content-Security-Policy on (Playwright's waits run through the
    # DevTools protocol, which it does not restrict); a refusal is an error of the page
    page = browser.new_page(viewport={"width": width, "height": height})
    errors: list[str] = []
    page.set_default_timeout(120000)  # ms: a hang detector on a loaded machine
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("console", lambda m: errors.append(m.text)
            if "Content Security Policy" in m.text else None)
    page.goto(live.url)
    _settle(page, 0)
    return page, errors


def _updates(page) -> int:
    return int(page.evaluate("Number(document.body.dataset.updates)"))


def _settle(page, before: int, timeout: float = 120.0) -> None:
    """Wait until the page has finished an update after the `before`-th one.

    Polled from here: ``page.wait_for_function`` evaluates its predicate in the page, which
    the page's CSP (no ``unsafe-eval``) refuses; ``page.evaluate`` goes through DevTools.
    """
    done = (f"Number(document.body.dataset.updates) > {before} && "
            "document.body.dataset.busy === '0'")
    deadline = time.monotonic() + timeout  # a hang detector on a loaded machine
    while not page.evaluate(done):
        assert time.monotonic() < deadline, f"no update after {before} within {timeout} s"
        page.wait_for_timeout(5)


def _change(page, selector: str, value: str) -> None:
    """Type `value` into a text box (or move a slider) and wait for the page to redraw."""
    before = _updates(page)
    page.fill(selector, value)
    if page.get_attribute(selector, "type") == "text":
        page.press(selector, "Enter")
    _settle(page, before)


def _values(page, selector: str) -> list[float]:
    return [float(v) for v in page.eval_on_selector_all(
        f"{selector} [data-value]", "els => els.map(e => e.dataset.value)")]


def _cli_json(run_main, *argv: str) -> dict:
    r = run_main(*argv, "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_free_posture_numbers_equal_ellipse_to_joint(browser, live, run_main):
    page, errors = _open(browser, live)
    page.check("input[name=mode][value=free]")
    _change(page, "#knee", "-60")
    _change(page, "#hip", "30")
    cli = _cli_json(run_main, "ellipse-to-joint", "--a=0.15", "--b=0.09", "--theta-e-deg=90",
                    "--knee-deg=-60", "--hip-deg=30")
    assert _values(page, "#kq-target") == [x for row in cli["K_q"] for x in row]
    assert _values(page, "#k-target") == [cli["k_knee"], cli["k_hip"], cli["coupling"]]
    # move the theta_e slider: the target follows the command line
    _change(page, "#theta-range", "30")
    assert page.input_value("#theta") == "30"
    cli = _cli_json(run_main, "ellipse-to-joint", "--a=0.15", "--b=0.09", "--theta-e-deg=30",
                    "--knee-deg=-60", "--hip-deg=30")
    assert _values(page, "#kq-target") == [x for row in cli["K_q"] for x in row]
    # forward mode: the realised K_q is `pamleg stiffness` at the pressures set
    _change(page, "#p-knee", "0.25")
    cli = _cli_json(run_main, "stiffness", "--knee-deg=-60", "--hip-deg=30",
                    "--pressure=knee=0.25", "--pressure=hip=0.3")
    assert _values(page, "#kq-real") == [x for row in cli["K_q"] for x in row]
    foot = live.api("foot-ellipse", [("knee_deg", "-60"), ("hip_deg", "30"),
                                     ("pressure", "knee=0.25"), ("pressure", "hip=0.3")])[1]
    assert _values(page, "#ellipse-real")[:2] == [foot["a"], foot["b"]]
    assert page.locator("#leg-svg ellipse.real").count() == 1
    # the scale sqrt(ab) moves a and b together, keeping a/b
    _change(page, "#scale-in", "0.2")
    a, b = float(page.input_value("#a")), float(page.input_value("#b"))
    assert a * b == pytest.approx(0.04, rel=1e-5) and a / b == pytest.approx(0.15 / 0.09, rel=1e-5)
    assert errors == []


def test_takeoff_slider_shows_the_plan(browser, live, run_main):
    page, errors = _open(browser, live)
    plan = _cli_json(run_main, "plan", "--a=0.15", "--b=0.09", "--theta-e-deg=90")
    for i in (0, 120):
        _change(page, "#time", str(i))
        # the page draws /api/plan-view: the plan's numbers to 6 significant digits
        assert float(page.get_attribute("#time-out", "data-value")) == pytest.approx(
            plan["t"][i], rel=VIEW_REL)
        assert _values(page, "#kq-real") == pytest.approx(
            [x for row in plan["K_q_realised"][i] for x in row], rel=VIEW_REL)
        shown = _values(page, "#muscles tbody tr td:nth-child(2)")
        assert shown == pytest.approx([plan["pressures"][m][i] / 1e6 for m in ("knee", "hip")],
                                      rel=VIEW_REL)
        assert page.text_content("#feasibility") == "feasible"
        assert page.locator("#cursor").count() == 1
    assert errors == []


def test_infeasible_sample_shows_its_reason(browser, live, run_main):
    page, _ = _open(browser, live)
    plan = _cli_json(run_main, "plan", "--a=0.15", "--b=0.09", "--theta-e-deg=90")
    last = len(plan["t"]) - 1
    assert plan["feasible"][last] is False and plan["reason"]["hip"][last] == "above-p-max"
    _change(page, "#time", str(last))
    assert page.text_content("#feasibility") == "infeasible: hip above-p-max"
    assert "bad" in page.get_attribute("#feasibility", "class")
    assert page.locator("#plan-svg rect.infeasible").count() == plan["feasible"].count(False)
    assert "hip" in page.text_content("#plan-text")


def test_infeasible_muscle_set_shows_the_plans_reason(browser, live, run_main):
    page, _ = _open(browser, live)
    before = _updates(page)
    page.select_option("#leg", "biarticular")
    _settle(page, before)
    for box, value in (("#b", "0.03"), ("#a", "0.3"), ("#theta", "0")):
        _change(page, box, value)
    plan = _cli_json(run_main, "plan", "--leg", "biarticular", "--a=0.3", "--b=0.03",
                     "--theta-e-deg=0")
    assert plan["feasible"][0] is False
    why = next(r["why"] for r in plan["infeasible"] if r["samples"][0] == 0)
    assert page.text_content("#feasibility") == f"infeasible: {plan['reason'][0]}: {why}"


def test_bad_value_is_refused_with_the_commands_message(browser, live, run_main):
    page, _ = _open(browser, live)
    _change(page, "#a", "abc")
    r = run_main("plan", "--a=abc", "--b=0.09", "--theta-e-deg=90", "--json")
    assert r.returncode == 2
    assert page.text_content("#message") == r.stderr.strip()
    assert page.is_visible("#message")
    assert "invalid" in page.get_attribute("#a", "class")
    _change(page, "#a", "20")  # out of range: the range is in the message
    r = run_main("plan", "--a=20", "--b=0.09", "--theta-e-deg=90", "--json")
    assert page.text_content("#message") == r.stderr.strip() and "10" in r.stderr
    _change(page, "#a", "0.15")
    assert not page.is_visible("#message")
    # a free posture needs no plan: the message is the one of ellipse-to-joint
    page.check("input[name=mode][value=free]")
    _change(page, "#b", "-1")
    r = run_main("ellipse-to-joint", "--a=0.15", "--b=-1", "--theta-e-deg=90",
                 f"--knee-deg={page.input_value('#knee')}",
                 f"--hip-deg={page.input_value('#hip')}", "--json")
    assert r.returncode == 2 and page.text_content("#message") == r.stderr.strip()


def test_leg_choice_redraws_every_muscle(browser, live, run_main):
    page, errors = _open(browser, live)
    before = _updates(page)
    page.select_option("#leg", "biarticular")
    _settle(page, before)
    assert page.locator("#muscles tbody tr").count() == 3
    assert page.locator("#leg-svg line.muscle").count() == 3
    plan = _cli_json(run_main, "plan", "--leg", "biarticular", "--a=0.15", "--b=0.09",
                     "--theta-e-deg=90")
    assert _values(page, "#kq-real") == pytest.approx(
        [x for row in plan["K_q_realised"][0] for x in row], rel=VIEW_REL)
    assert page.locator("#real-svg rect.cell").count() > 10
    assert errors == []


@pytest.mark.parametrize("width", [1280, 420])
def test_screenshot(browser, live, tmp_path, width):
    page, errors = _open(browser, live, width=width)
    _change(page, "#time", "100")
    path = tmp_path / f"explore-{width}x800.png"
    page.screenshot(path=str(path), full_page=True)
    assert path.stat().st_size > 20_000
    # nothing wider than the window: the page reflows instead of scrolling sideways
    assert page.evaluate("document.documentElement.scrollWidth") <= width
    print(f"\nscreenshot {path} (last update {page.evaluate('document.body.dataset.updateMs')} ms)")
    assert errors == []


def _api_requests(page) -> list[str]:
    """The page's API requests from now on: ``endpoint?query`` of each, in order."""
    seen: list[str] = []
    page.on("request", lambda r: seen.append(r.url.split("/api/", 1)[1])
            if "/api/" in r.url else None)
    return seen


def _theta_plan_matches(page, run_main, theta: str, i: int) -> None:
    """What the page shows at sample `i` is the plan (and ellipse-to-joint) of `theta`."""
    plan = _cli_json(run_main, "plan", "--a=0.15", "--b=0.09", f"--theta-e-deg={theta}")
    assert _values(page, "#kq-real") == pytest.approx(
        [x for row in plan["K_q_realised"][i] for x in row], rel=VIEW_REL)
    shown = _values(page, "#muscles tbody tr td:nth-child(2)")
    assert shown == pytest.approx([plan["pressures"][m][i] / 1e6 for m in ("knee", "hip")],
                                  rel=VIEW_REL)
    bad = ", ".join(f"{j} {r[i]}" for j, r in plan["reason"].items() if r[i] != "ok")
    assert page.text_content("#feasibility") == (
        "feasible" if plan["feasible"][i] else f"infeasible: {bad}")
    # the target: the plan's own K_q target at that sample (J^T K_F J, Eq. 21)
    assert _values(page, "#kq-target") == pytest.approx(
        [x for row in plan["K_q_target"][i] for x in row], rel=1e-9, abs=1e-9)
    # the chart: one point per sample of each muscle's planned pressure, in MPa
    for m in ("knee", "hip"):
        points = page.get_attribute(f"#plan-svg polyline.pressure[data-muscle={m}]", "points")
        assert len(points.split()) == sum(p is not None for p in plan["pressures"][m])


def test_theta_redraw_is_one_plan_view_request(browser, live, run_main):
    page, errors = _open(browser, live)
    _change(page, "#time", "60")
    seen = _api_requests(page)
    _change(page, "#theta-range", "70")
    # one round trip: the plan's curves and the numbers at the sample; the drawing and
    # the realisable grid at this posture were asked before and do not depend on theta_e
    assert [q.split("?")[0] for q in seen] == ["plan-view"]
    assert "theta_e_deg=70" in seen[0] and "sample=60" in seen[0]
    _theta_plan_matches(page, run_main, "70", 60)
    assert page.locator("#cursor").count() == 1
    assert float(page.get_attribute("#real-marker", "cx")) == pytest.approx(44 + 340 * 70 / 180)
    assert float(page.get_attribute("[data-update-ms]", "data-update-ms")) > 0
    assert errors == []


def test_fast_theta_moves_draw_only_the_newest(browser, live, run_main):
    page, errors = _open(browser, live)
    seen = _api_requests(page)
    before = _updates(page)
    # five moves in one task: the first is asked at once, the four others wait and
    # are merged into one update with the last value
    page.eval_on_selector("#theta-range", """(r) => { for (const v of [50, 55, 60, 65, 120]) {
        r.value = String(v); r.dispatchEvent(new Event("input")); } }""")
    _settle(page, before + 1)
    views = [q for q in seen if q.startswith("plan-view?")]
    assert len(views) == 2
    assert "theta_e_deg=50" in views[0] and "theta_e_deg=120" in views[1]
    assert page.input_value("#theta") == "120"
    _theta_plan_matches(page, run_main, "120", 0)
    assert errors == []
