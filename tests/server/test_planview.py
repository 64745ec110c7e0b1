"""``/api/plan-view``: the page's compact redraw answer against the full plan.

Its numbers are the plan's (``/api/plan``, equal to ``pamleg plan --json``) to
its rounding (6 significant digits); the answers at the sample are those of
``/api/ellipse-to-joint`` and ``/api/stiffness`` themselves, and they agree with
the plan's own target and realised stiffness; every key is documented in
docs/explore.md; bad input is a 400 with one line.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest

from pamleg.server.planview import DIGITS, parse_sample, plan_view, reason_texts, rounded

DOC = Path(__file__).resolve().parents[2] / "docs" / "explore.md"
#: Rounding to DIGITS significant digits moves a number by at most half a unit of the
#: last digit kept: 5e-6 of its leading digit.
REL = 0.5 * 10.0 ** (1 - DIGITS)

#: (query of /api/plan, samples at which `at` is checked)
CASES = [
    ({"a": "0.15", "b": "0.09", "theta_e_deg": "90"}, (0, 120, 200)),      # 194-200 infeasible
    ({"a": "0.2", "b": "0.05", "theta_e_deg": "30", "best_diagonal": "feasible"}, (50,)),
    ({"a": "0.15", "b": "0.09", "theta_e_deg": "60", "leg": "biarticular"}, (0, 200)),
    ({"a": "0.3", "b": "0.03", "theta_e_deg": "0", "leg": "biarticular"}, (0,)),  # infeasible
    ({"a": "0.1", "b": "0.1", "theta_e_deg": "0", "with_torque": "1", "leg": "antagonistic"},
     (100,)),
]


def _close(view: list, plan: list) -> bool:
    """Equal to the rounding, None where the plan has None."""
    assert len(view) == len(plan)
    return all((v is None) == (p is None) and (p is None or math.isclose(v, p, rel_tol=REL))
               for v, p in zip(view, plan, strict=True))


@pytest.mark.parametrize(("query", "samples"), CASES)
def test_numbers_are_the_plans(live, query, samples):
    status, plan = live.api("plan", query)
    assert status == 200
    status, view = live.api("plan-view", query)
    assert status == 200
    n = len(plan["t"])
    assert view["samples"] == n and view["sample"] is None and view["at"] is None
    assert _close(view["t"], plan["t"]) and _close(view["error"], plan["error"])
    for j in ("knee", "hip"):
        assert _close(view["posture"][j], plan["posture"][j])
    assert list(view["pressures"]) == list(plan["pressures"])
    for m, p in plan["pressures"].items():
        assert _close(view["pressures"][m], p)
    for k in ("a", "b", "theta_e"):
        assert _close(view["realised"][k], plan["realised"][k])
    assert view["feasible"] == plan["feasible"]
    K = plan["K_q_realised"]
    for e, (r, c) in enumerate(((0, 0), (0, 1), (1, 0), (1, 1))):
        assert _close(view["K_q_realised"][e], [k[r][c] for k in K])
    assert [s == "ok" for s in view["reason"]] == plan["feasible"]
    assert len(view["runs"]) == len(plan["infeasible"])


@pytest.mark.parametrize(("query", "samples"), CASES)
def test_at_a_sample_the_posture_queries_answer(live, query, samples):
    status, plan = live.api("plan", query)
    for i in samples:
        status, view = live.api("plan-view", {**query, "sample": str(i)})
        assert status == 200 and view["sample"] == i
        posture = {"knee_deg": repr(math.degrees(plan["posture"]["knee"][i])),
                   "hip_deg": repr(math.degrees(plan["posture"]["hip"][i])),
                   "ignore_limits": "1", **({"leg": query["leg"]} if "leg" in query else {})}
        ellipse = {k: query[k] for k in ("a", "b", "theta_e_deg")}
        pressures = [("pressure", f"{m}={p[i] / 1e6!r}") for m, p in plan["pressures"].items()
                     if p[i] is not None]
        assert view["at"]["ellipse_to_joint"] == live.api("ellipse-to-joint",
                                                           {**ellipse, **posture})[1]
        assert view["at"]["stiffness"] == live.api("stiffness",
                                                   [*posture.items(), *pressures])[1]
        # independently: the target is the plan's J^T K_F J, and the planned pressures
        # give back the stiffness the plan says they realise
        e2j, stiff = view["at"]["ellipse_to_joint"], view["at"]["stiffness"]
        assert sum(e2j["K_q"], []) == pytest.approx(sum(plan["K_q_target"][i], []),
                                                    rel=1e-12, abs=1e-12)
        assert sum(stiff["K_q"], []) == pytest.approx(sum(plan["K_q_realised"][i], []),
                                                      rel=1e-9, abs=1e-9)
        for m, p in plan["pressures"].items():
            if p[i] is not None:
                assert stiff["muscles"][m]["pressure"] == pytest.approx(p[i], rel=1e-15)


def test_reasons_are_what_the_page_shows(live):
    status, plan = live.api("plan", CASES[0][0])
    status, view = live.api("plan-view", CASES[0][0])
    assert view["reason"][200] == "hip above-p-max" and view["reason"][0] == "ok"
    assert view["runs"] == ["hip above-p-max samples 194-200"]
    status, plan = live.api("plan", CASES[3][0])
    status, view = live.api("plan-view", CASES[3][0])
    why = next(r["why"] for r in plan["infeasible"] if r["samples"][0] == 0)
    assert view["reason"][0] == f"{plan['reason'][0]}: {why}"
    assert why in view["runs"]


def test_smaller_than_the_plan(live):
    query = {"a": "0.15", "b": "0.09", "theta_e_deg": "90"}
    sizes = {e: len(live.get(f"/api/{e}?a=0.15&b=0.09&theta_e_deg=90&sample=100"
                             if e == "plan-view" else
                             "/api/plan?a=0.15&b=0.09&theta_e_deg=90")[2])
             for e in ("plan", "plan-view")}
    assert sizes["plan-view"] < 0.3 * sizes["plan"], sizes
    body = live.get("/api/plan-view?a=0.15&b=0.09&theta_e_deg=90&sample=100")[2]
    # rounded: no float of the arrays prints more than DIGITS significant digits
    view = json.loads(body)
    for x in view["t"] + view["pressures"]["hip"] + view["error"]:
        assert x is None or _digits(x) <= DIGITS, x
    assert live.api("plan", query)[0] == 200


def _documented_keys() -> set[str]:
    text = DOC.read_text(encoding="utf-8")
    section = text.split("### `/api/plan-view`", 1)[1].split("\n### ", 1)[0]
    return set(re.findall(r"^\| `([a-zA-Z_]+)` \|", section, flags=re.M))


def test_every_key_is_documented(live):
    documented = _documented_keys()
    status, view = live.api("plan-view", {"a": "0.15", "b": "0.09", "theta_e_deg": "90",
                                          "sample": "3"})
    assert set(view) == documented
    rows = {line.split("|")[1].strip().strip("`"): line
            for line in DOC.read_text(encoding="utf-8").splitlines()
            if line.startswith("| `") and line.split("|")[1].strip().strip("`") in documented}
    for key in ("posture", "realised", "at"):  # nested keys named in their row
        for sub in view[key]:
            assert f"`{sub}`" in rows[key], (key, sub)
    for key in ("t", "posture", "pressures", "realised", "K_q_realised"):  # units given
        assert rows[key].split("|")[2].strip() not in ("", "–"), key


@pytest.mark.parametrize(("query", "line"), [
    ({"sample": "x"}, "pamleg: error: plan-view: sample: expected a sample index (a whole "
                      "number from 0), got 'x'"),
    ({"sample": "-1"}, "pamleg: error: plan-view: sample: expected a sample index"),
    ({"sample": "1.5"}, "pamleg: error: plan-view: sample: expected a sample index"),
    ({"sample": ""}, "pamleg: error: plan-view: sample: expected a sample index"),
    ({"sample": "201"}, "pamleg: error: plan-view: sample 201 is outside the plan's samples "
                        "0..200"),
    ({"nosuch": "1"}, "pamleg: error: plan-view: unknown query key 'nosuch'; the keys are "
                      "leg, sample, a, b, theta_e_deg"),
    ({"out": "x"}, "pamleg: error: plan-view: unknown query key 'out'"),
    ({"leg": "/etc/passwd"}, "pamleg: error: plan-view: leg: '/etc/passwd' is not a leg"),
])
def test_bad_input_is_400_with_one_line(live, query, line):
    status, body = live.api("plan-view", {"a": "0.15", "b": "0.09", "theta_e_deg": "90",
                                          **query})
    assert status == 400 and set(body) == {"error"}
    assert body["error"].startswith(line) and "\n" not in body["error"]


@pytest.mark.parametrize("query", [
    {"a": "x", "b": "0.09", "theta_e_deg": "90"},
    {"a": "0.15", "b": "0.09", "theta_e_deg": "inf"},
    {"a": "0.15", "b": "0.09"},
    {"a": "0.15", "b": "0.09", "theta_e_deg": "90", "best_diagonal": "", "leg": "biarticular"},
])
def test_the_plans_refusals_are_the_plans_lines(live, query):
    status, body = live.api("plan-view", {**query, "sample": "0"})
    assert status == 400
    assert body == live.api("plan", query)[1]


def test_sample_twice_is_refused(live):
    status, body = live.api("plan-view", [("a", "0.15"), ("b", "0.09"), ("theta_e_deg", "90"),
                                          ("sample", "1"), ("sample", "2")])
    assert status == 400 and body == {"error": "pamleg: error: plan-view: sample: given more "
                                               "than once"}


# ---------------------------------------------------------------- the functions alone
@pytest.mark.parametrize(("x", "want"), [(0.1234564, 0.123456), (0.1234565001, 0.123457),
                                         (-98765.449, -98765.4), (0.0, 0.0),
                                         (1e-300, 1e-300), (0.018000000000000002, 0.018),
                                         (123456789.0, 123457000.0)])
def test_rounded(x, want):
    assert rounded([x, None]) == [want, None]
    assert math.isclose(rounded([x])[0], x, rel_tol=REL)


def _digits(x: float) -> int:
    """Significant digits of the shortest decimal that gives `x` back (what JSON prints)."""
    mantissa = re.sub(r"e.*$", "", repr(abs(x))).replace(".", "")
    return len(mantissa.strip("0")) if x else 1


def test_rounded_by_property():
    values = [math.ldexp(1.0 + k / 97.0, e) * s for k in range(97) for e in range(-1000, 1000, 7)
              for s in (1, -1)]
    mismatch = 0
    for x, r in zip(values, rounded(values), strict=True):
        assert math.isclose(r, x, rel_tol=REL) and _digits(r) <= DIGITS, (x, r)
        mismatch += r != float(f"{x:.{DIGITS}g}")  # a tie that x 10^k moved: either is right
    assert mismatch <= len(values) // 1000


def test_parse_sample():
    assert parse_sample([]) is None and parse_sample(["0"]) == 0 and parse_sample(["17"]) == 17
    for bad in (["x"], ["-1"], ["1e2"], ["٣"], ["1", "1"]):
        with pytest.raises(ValueError, match="sample"):
            parse_sample(bad)


def test_reason_texts_of_both_layouts():
    per_joint = {"reason": {"knee": ["ok", "ok", "below-zero"], "hip": ["ok", "above-p-max",
                                                                        "above-p-max"]},
                 "infeasible": [{"joint": "hip", "reason": "above-p-max", "samples": [1, 2]},
                                {"joint": "knee", "reason": "below-zero", "samples": [2, 2]}]}
    assert reason_texts(per_joint) == (
        ["ok", "hip above-p-max", "knee below-zero, hip above-p-max"],
        ["hip above-p-max samples 1-2", "knee below-zero samples 2-2"])
    per_sample = {"reason": ["coupling-sign", "ok", "above-p-max"],
                  "infeasible": [{"reason": "coupling-sign", "muscle": None, "samples": [0, 0],
                                  "why": "no routing gives it"},
                                 {"reason": "above-p-max", "muscle": "bi", "samples": [2, 2]}]}
    assert reason_texts(per_sample) == (
        ["coupling-sign: no routing gives it", "ok", "above-p-max"],
        ["no routing gives it", "bi above-p-max samples 2-2"])


def test_plan_view_keeps_nulls():
    plan = {"t": [0.0, 0.1], "posture": {"knee": [-1.0, -1.1], "hip": [0.5, 0.6]},
            "pressures": {"knee": [1.5e5, None]}, "feasible": [True, False],
            "reason": {"knee": ["ok", "above-p-max"]}, "infeasible": [],
            "realised": {"a": [0.1, None], "b": [0.05, 0.05], "theta_e": [1.0, None]},
            "error": [0.0, 0.25],
            "K_q_realised": [[[1.0, 0.0], [0.0, 2.0]], [[3.0, 0.5], [0.5, 4.0]]]}
    v = plan_view(plan)
    assert v["pressures"]["knee"] == [1.5e5, None] and v["realised"]["a"] == [0.1, None]
    assert v["K_q_realised"] == [[1.0, 3.0], [0.0, 0.5], [0.0, 0.5], [2.0, 4.0]]
    assert v["samples"] == 2 and v["reason"] == ["ok", "knee above-p-max"]
    json.dumps(v, allow_nan=False)
