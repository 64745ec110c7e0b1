"""The report's Dynamics section: simulated jumps and the claims they decide.

One light reproduce (one paper figure builder, a small grid) and one small
:func:`compute_dynamics`; the evidence tests flip a measured verdict and check
the claims follow it.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import re

import pytest

import pamleg
from pamleg.io.artifacts import Check
from pamleg.report import claims as claims_mod
from pamleg.report import claims_text
from pamleg.report import figures as figures_mod
from pamleg.report import writer as writer_mod
from pamleg.sim.control import CONTROLLERS
from pamleg.studies import jump_evidence as dyn_mod
from pamleg.studies import report_numbers as compute_mod
from pamleg.studies.jump_evidence import (
    DECIDING_CONTROLLER,
    MUSCLE_CONTROLLERS,
    REPORT_CONTROLLERS,
)
from pamleg.studies.reach_finding import reach_finding

TINY = {"n_values": 11, "n_grid": 101}
SMALL_GRID = (60.0, 90.0)
SMALL_SCALES = (1.0, dyn_mod.CARRY_SCALE)


@pytest.fixture(scope="module")
def dynamics():
    return dyn_mod.compute_dynamics(pamleg.reference_leg(), theta_e_deg=SMALL_GRID,
                                    scales=SMALL_SCALES)


@pytest.fixture(scope="module")
def computation():
    return compute_mod.compute(pamleg.reference_leg(), **TINY)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setattr(figures_mod, "BUILDERS", ("_fig11_landing_postures",))
    real = dyn_mod.compute_dynamics
    mp.setattr(writer_mod, "compute_dynamics",
               lambda leg, takeoff: real(leg, theta_e_deg=SMALL_GRID, scales=SMALL_SCALES,
                                         takeoff=takeoff))
    try:
        out = tmp_path_factory.mktemp("dyn") / "o"
        yield writer_mod.reproduce(pamleg.reference_leg(), out, **TINY)
    finally:
        mp.undo()


def _row(claims, topic, start):
    return next(c for c in claims if c.topic == topic and c.paper.startswith(start))


def test_the_runs_condition_is_the_papers_and_the_evidence_is_the_reports():
    """Conclusion 2's a/b and θe, held here for the runs, are the ones the report quotes."""
    from pamleg.report.claims_dynamics import JumpEvidence
    from pamleg.report.paper import PAPER

    assert dyn_mod.STABLE_JUMP == PAPER["stable_jump"]
    assert JumpEvidence is dyn_mod.JumpEvidence


def test_runs_cover_every_controller_and_the_stated_ellipses(dynamics):
    st = pamleg.reference_leg().study
    assert REPORT_CONTROLLERS == CONTROLLERS == ("pam", "impedance", "feedback")
    assert [r.controller for r in dynamics.jumps] == list(REPORT_CONTROLLERS)
    # the leg's jump is pamleg simulate's default: the [study] held ellipse (no [plan])
    assert all((r.a, r.b, r.theta_e) == (st.a, st.b, st.theta_e)
               for r in dynamics.jumps + dynamics.variant)
    assert all(r.result is not None for r in dynamics.jumps + dynamics.variant)
    # both pressure models: the leg's lag for every controller, the valve for the muscles
    assert {r.pneumatics for r in dynamics.jumps + dynamics.ratio + dynamics.grid} == {"lag"}
    assert [(r.controller, r.pneumatics) for r in dynamics.variant] == [
        (c, "valve") for c in MUSCLE_CONTROLLERS]
    # Conclusion 2: a/b = 4, θe = 90° at the [study] scale and at the carrying scale
    got = {(r.controller, round(r.a, 12)) for r in dynamics.ratio}
    assert got == {(c, round(s * st.a, 12)) for c in REPORT_CONTROLLERS for s in SMALL_SCALES}
    assert all(math.isclose(r.a / r.b, 4.0) and math.isclose(r.theta_e, math.pi / 2)
               for r in dynamics.ratio)
    # the grid: one a/b and scale, the θe asked for
    assert {(r.a, r.b) for r in dynamics.grid} == {
        (dyn_mod.CARRY_SCALE * st.a, dyn_mod.CARRY_SCALE * st.b)}
    assert sorted({round(math.degrees(r.theta_e), 9) for r in dynamics.grid}) == [60, 90]


def test_verdicts_come_from_the_measured_runs(dynamics):
    # the measured verdicts on the reference leg (docs/simulation.md): the ideal controller
    # lands Conclusion 2's ellipse at both scales and the grid's at θe = 90°; the muscles
    # cannot give the take-off's torque, so neither pam nor feedback lands
    dec = [r for r in dynamics.ratio if r.controller == DECIDING_CONTROLLER]
    ev = dynamics.jump_evidence()
    assert ev.stable is any(r.stable for r in dec)
    assert ev.with_cause == (sum(r.stable for r in dec), len(dec))
    imp90 = next(r for r in dynamics.grid if r.controller == "impedance"
                 and math.isclose(r.theta_e, math.pi / 2))
    assert imp90.stable
    fb90 = next(r for r in dynamics.grid if r.controller == DECIDING_CONTROLLER
                and math.isclose(r.theta_e, math.pi / 2))
    assert dynamics.landing_evidence().stable is fb90.stable
    study = {r.controller: r for r in dynamics.ratio
             if math.isclose(r.a, pamleg.reference_leg().study.a)}
    assert study["impedance"].stable, study["impedance"].reasons
    assert not study["pam"].stable and not study["feedback"].stable
    # the feedback rows say why: the take-off's torque is out of the muscles' reach
    reach = dynamics.reach
    assert reach.unreachable > 0
    for e in (ev, dynamics.landing_evidence(), dynamics.perpendicular_evidence()):
        assert e.computed.startswith(f"With {DECIDING_CONTROLLER}")
        assert (f"cannot give the take-off's torque at {reach.unreachable} of "
                f"{reach.t.size} samples") in e.computed
        # the other controllers are counted beside the deciding one
        assert "impedance (ideal joint torques)" in e.computed
    assert all(r.reasons for r in dynamics.ratio + dynamics.grid)
    # the pam runs say how far their planned pressures are from the ellipse (the plan's own
    # K_F error), so a muscle failure is not read as the ellipse's; the feedback runs how
    # often the muscles missed its torque
    for r in dynamics.ratio + dynamics.grid:
        if r.result is None:
            continue
        if r.controller == "pam":
            err = float(r.result.plan.error.mean())
            assert r.plan_fit()[0] == pytest.approx(err)
            assert f"miss the ellipse's K_F by {100 * err:.0f} %" in r.summary()
        if r.controller == "feedback":
            short = r.result.achieved["torque_shortfall"]["fraction"]
            assert r.shortfall() == short
            assert f"short of the feedback torque at {100 * short:.0f} %" in r.summary()
        else:
            assert r.shortfall() is None


def test_the_reach_finding_is_the_leg_jumps_plans(dynamics):
    """Dynamics.reach reads the leg's jump's own JumpPlan.torque_reach, number for number."""
    from pamleg.sim.jump import plan_jump
    from pamleg.sim.mjcf import build_model

    leg = pamleg.reference_leg()
    st = leg.study
    plan = plan_jump(build_model(leg), st.a, st.b, st.theta_e)
    tr, f = plan.torque_reach, dynamics.reach
    for name in ("torque_needed", "interval", "sliced", "reachable", "outside"):
        assert getattr(f, name) == pytest.approx(getattr(tr, name), rel=1e-12, abs=1e-12)
    assert list(f.runs) == tr.runs(plan.takeoff.t)
    assert f.per_joint == reach_finding(tr, plan.takeoff.t).per_joint


def _flip(dyn, which, stable, controllers=REPORT_CONTROLLERS):
    """`dyn` with every run of `which` by `controllers` measured as `stable`, the rest not.

    Each flipped run takes the landing of the impedance run at θe = 90° (touched down
    with the centroid-foot line vertical), its verdict changed.
    """
    base = next(r.result for r in dyn.grid if r.controller == "impedance"
                and math.isclose(r.theta_e, math.pi / 2))
    runs = []
    for r in getattr(dyn, which):
        ok = stable if r.controller in controllers else not stable
        res = dataclasses.replace(base, controller=r.controller,
                                  landing={**base.landing, "stable": ok})
        if which == "ratio" and r.controller == DECIDING_CONTROLLER:  # its hops alike
            res = _hops_of(res, dyn_mod.REPORT_HOPS, 0.0, ok)
        runs.append(dataclasses.replace(r, result=res, error=None))
    return dataclasses.replace(dyn, **{which: tuple(runs)})


def _hops_of(result, n, spread, stable):
    """`result` as `n` hops of its jump, each `stable`, their apex spread `spread`."""
    hop = {"hop": 1, "start_time": 0.0, "achieved": result.achieved,
           "landing": {**result.landing, "stable": stable}}
    return dataclasses.replace(
        result, hops=tuple({**hop, "hop": i + 1} for i in range(n)),
        hop_summary={"requested": n, "completed": n, "all_stable": stable,
                     "apex_spread": spread, "stopped": None})


def _dynamics_rows(computation, dynamics):
    rows = claims_mod.claims(computation, stable_jump=dynamics.jump_evidence(),
                             stable_landing=dynamics.landing_evidence(),
                             perpendicular=dynamics.perpendicular_evidence())
    return (_row(rows, "Conclusion 2", "with a/b = 4"),
            _row(rows, "Conclusion 3", "when the ellipse angle"),
            _row(rows, "Section 6", "when the line from the centroid"))


# every run stable, with the claimed condition or without: existence, no contrast
@pytest.mark.parametrize("stable,verdict", [(True, "existence_only"), (False, "disagree")])
def test_changing_the_evidence_changes_the_verdicts(computation, dynamics, stable, verdict):
    for which in ("ratio", "grid"):
        dynamics = _flip(dynamics, which, stable)
    c2, c3, s6 = _dynamics_rows(computation, dynamics)
    assert (c2.verdict, c3.verdict, s6.verdict) == (verdict,) * 3
    assert dynamics.jump_evidence().computed in c2.computed
    assert all("simulation" in c.legend for c in (c2, c3, s6))
    assert "MuJoCo" in claims_text.LEGEND["simulation"]
    assert "feedback" in claims_text.LEGEND["simulation"]


@pytest.mark.parametrize("stable,verdict", [(True, "existence_only"), (False, "disagree")])
def test_the_feedback_runs_decide_the_rows(computation, dynamics, stable, verdict):
    """Only the muscles closing the loop decide: the other controllers landing the other way
    change no verdict."""
    for which in ("ratio", "grid"):
        dynamics = _flip(dynamics, which, stable, controllers=(DECIDING_CONTROLLER,))
    others = [r for r in dynamics.ratio + dynamics.grid if r.controller != DECIDING_CONTROLLER]
    assert others and all(r.stable is not stable for r in others)
    rows = _dynamics_rows(computation, dynamics)
    assert [c.verdict for c in rows] == [verdict] * 3
    for c in rows:
        assert f"{DECIDING_CONTROLLER}" in c.computed and "decided by" not in c.paper


def test_a_condition_no_run_met_decides_nothing(computation, dynamics):
    """No feedback landing touched down perpendicular: Section 6 is not measured, neither
    for nor against."""
    ev = dynamics.perpendicular_evidence()
    dec = [r for r in dynamics.grid if r.controller == DECIDING_CONTROLLER]
    lines = [r.touchdown_line_deg() for r in dec]
    near = [d for d in lines if abs(d - 90.0) <= dyn_mod.PERPENDICULAR_TOL_DEG]
    assert ev.with_cause[1] == len(near)
    s6 = _dynamics_rows(computation, dynamics)[2]
    if not near:  # the reference leg's feedback landings touch down slanted
        assert s6.verdict == "cannot_check"
        assert "the claimed condition did not occur with the muscles" in ev.computed
        assert all(ch.passed is None for ch in ev.checks())
    unmet = dyn_mod.JumpEvidence(False, "no run under the condition", "how",
                                 with_cause=(0, 0), without_cause=(0, 4))
    assert [ch.passed for ch in unmet.checks()] == [None, None]
    assert "no jump met the claimed condition" in unmet.checks()[1].text


def test_extra_evidence_joins_the_conclusion_2_row(computation, dynamics):
    """The place for repeated hops: further sub-checks passed to jump_evidence."""
    dynamics = _flip(dynamics, "ratio", True)
    hops = Check("existence", False, "3 hops in a row: the second lands in the knee limit",
                 "repeated hops")
    ev = dynamics.jump_evidence(extra=[hops])
    assert ev.extra == (dynamics.hops_check(), hops) and ev.checks()[-1] is hops
    c2 = _row(claims_mod.claims(computation, stable_jump=ev), "Conclusion 2", "with a/b = 4")
    assert c2.verdict == "disagree" and hops.text in c2.computed
    assert _row(claims_mod.claims(computation, stable_jump=dynamics.jump_evidence()),
                "Conclusion 2", "with a/b = 4").verdict == "existence_only"
    with pytest.raises(ValueError, match="Check"):
        dyn_mod.JumpEvidence(True, "what", "how", extra=("hops landed",))


def _hopped(dyn, spread, stable=True):
    """`dyn` with its deciding Conclusion 2 runs measured as REPORT_HOPS hops of one jump."""
    runs = tuple(r if r.controller != DECIDING_CONTROLLER or r.result is None else
                 dataclasses.replace(r, result=_hops_of(r.result, dyn_mod.REPORT_HOPS, spread,
                                                        stable))
                 for r in dyn.ratio)
    return dataclasses.replace(dyn, ratio=runs)


def test_conclusion_2_rests_on_repeated_hops(dynamics):
    """The deciding runs hop REPORT_HOPS times; the row's hops check reads their hops."""
    runs = [r for r in dynamics.ratio if r.controller == DECIDING_CONTROLLER]
    assert runs
    for r in dynamics.ratio:
        if r.result is not None:
            want = dyn_mod.REPORT_HOPS if r.controller == DECIDING_CONTROLLER else 1
            assert r.result.hop_summary["requested"] == want
    check = dynamics.hops_check()
    assert check.name == "repeated hops" and check.role == "existence"
    assert check in dynamics.jump_evidence().checks()
    # the reference leg's muscles cannot give its take-off's torque: no run hops on
    assert check.passed is False
    assert f"0 of {dyn_mod.REPORT_HOPS} hops stable" in check.text
    # every hop stable and alike: the leg can jump again; too unlike, or a fall: it cannot
    assert _hopped(dynamics, 0.01).hops_check().passed is True
    assert _hopped(dynamics, 2 * dyn_mod.HOPS_APEX_SPREAD).hops_check().passed is False
    assert _hopped(dynamics, 0.01, stable=False).hops_check().passed is False
    assert "apex spread 1 %" in _hopped(dynamics, 0.01).hops_check().text


def test_without_evidence_the_dynamics_rows_cannot_be_checked(computation):
    rows = claims_mod.claims(computation)
    for topic, start in (("Conclusion 2", "with a/b = 4"),
                         ("Conclusion 3", "when the ellipse angle"),
                         ("Section 6", "when the line from the centroid")):
        assert _row(rows, topic, start).verdict == "cannot_check"


@pytest.mark.slow
def test_reproduce_has_the_dynamics_section(built):
    html = (built.out / "report.html").read_text("utf-8")
    assert "<h2>Dynamics</h2>" in html
    dyn = built.dynamics
    files = {p.name for p in built.out.iterdir()}
    # every controller's achieved numbers, beside the plan, and the muscle controllers'
    # again through the valve
    assert [(r.controller, r.pneumatics) for r in dyn.jumps + dyn.variant] == [
        (c, "lag") for c in REPORT_CONTROLLERS] + [(c, "valve") for c in MUSCLE_CONTROLLERS]
    for r in dyn.jumps + dyn.variant:
        v = r.result.achieved["liftoff_velocity"]
        assert f"achieved, {r.controller}, {r.pneumatics}" in html
        assert f"({v[0]:.3f}, {v[1]:.3f})" in html
        assert f"{1e3 * r.result.achieved['apex_height']:.1f}" in html
    for r in dyn.jumps:
        for stem in ("sim_joint_angles", "sim_centroid_path", "sim_ground_reaction"):
            name = f"{stem}_{r.controller}"
            assert {f"{name}.png", f"{name}.svg", f"{name}.csv"} <= files
            assert f'id="{name}"' in html
    # the torque reach: its figure and its table, in its own part of the section
    assert {"sim_torque_reach.png", "sim_torque_reach.svg", "sim_torque_reach.csv"} <= files
    i = html.index("<h3>Torque reach of the take-off</h3>")
    assert i < html.index('id="sim_torque_reach"') < html.index("<h3>Conclusion 2")
    assert "What a designer changes: an antagonist" in html
    p = dyn.jumps[0].result.planned
    assert f"{1e3 * p['apex_height']:.1f}" in html and ">planned<" in html
    # the section sits after the paper's figures, its figures inside it
    assert html.index("<h2>Dynamics</h2>") < html.index('id="sim_joint_angles_pam"')
    assert 'id="sim_joint_angles_feedback"' in html
    # no NaN or infinity in the text of the report (images stripped)
    text = re.sub(r'src="data:[^"]*"', "", html)
    assert not re.search(r"\b(nan|NaN|inf|Infinity)\b", text)


@pytest.mark.slow
def test_reproduce_claims_rest_on_the_simulation(built):
    ev = {"Conclusion 2": built.dynamics.jump_evidence(),
          "Conclusion 3": built.dynamics.landing_evidence()}
    for cl in built.claims:
        if cl.topic in ev and ("stable" in cl.paper or "land" in cl.paper):
            e = ev[cl.topic]
            assert cl.verdict == ("disagree" if not e.stable or e.contrast() is False else
                                  "agree" if e.contrast() else "existence_only")
            assert ev[cl.topic].computed in cl.computed
    with open(built.out / "claims.csv", encoding="utf-8") as f:
        table = list(csv.DictReader(f))
    s6 = [r for r in table if r["paper says"].startswith("when the line from the centroid")]
    e = built.dynamics.perpendicular_evidence()
    # no feedback landing under the condition: not measured; else decided as the others
    want = ("cannot be checked" if not e.with_cause[1] else "disagree" if not e.stable
            or e.contrast() is False else "agree" if e.contrast() else "existence only")
    assert len(s6) == 1 and s6[0]["verdict"] == want
    for r in table:
        assert not re.search(r"\b(nan|inf)\b", r["pamleg computes"], re.I)


def test_a_leg_without_body_skips_the_section_with_a_note(reference_leg_dict, tmp_path,
                                                          monkeypatch):
    reference_leg_dict.pop("body")
    leg = pamleg.leg_from_dict(reference_leg_dict, "<no body>")
    figs, dyn, note = writer_mod._dynamics_parts(leg, None)
    assert (figs, dyn) == ([], None) and "body" in note
