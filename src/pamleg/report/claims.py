"""The claims table: each numeric or directional claim of the paper beside pamleg's result.

Every "pamleg computes" cell and every verdict is formatted from a
:class:`~pamleg.report.compute.Computation`; the only numbers typed here are
the paper's, quoted from :data:`pamleg.report.paper.PAPER`, and the stated
tolerances below.

One row per claim of the paper.  A row holds its sub-checks
(:class:`pamleg.artifacts.Check`) and its verdict is derived from them by the
rules of docs/claims.md (:func:`pamleg.artifacts.derive_verdict`): *agree*
needs the claim's content (its number, or its effect under the intervention
it names) shown, not mere coexistence; *disagree* needs evidence against;
*existence only*, *depends on the convention*, *consistent by construction*,
*cannot be checked* and *finding* (not a claim of the paper) are counted
apart.  A method shared by several rows is written once, in :data:`LEGEND`.

On the reference leg (:func:`calibrated_to_paper`) the rows its calibration
fitted or chose it for are consistent by construction (README, "The reference
leg and its calibration"; ``examples/calibrate_reference_leg.py --check``):
Conclusion 1's ranges, the six trends of Sections 5.2.1-5.2.2 and "every a
from 0.13 to 0.16 keeps both joints in range".  On every leg, the rows that
compare an input of the leg file with the paper's own value, and the trends
Eq. (20) itself imposes, are consistent by construction too.

Conclusion 2's stable jump, Conclusion 3's stable landing near θe = 90° and
Section 6's perpendicular centroid-foot line are claims about dynamics: their
rows are "cannot be checked" unless the simulation's evidence is passed in
(:class:`JumpEvidence`, ``claims(c, stable_jump=..., stable_landing=...,
perpendicular=...)``; :mod:`pamleg.report.dynamics` measures it for the report).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, fields, replace

import numpy as np

from ..artifacts import CLAIM_VERDICTS, Check, Claim
from ..ellipse import foot_stiffness
from ..joint import evaluate_joint
from ..kinematics import jacobian
from ..leg import Leg, reference_leg
from ..studies import JOINTS, Family, Feasibility, Interval
from .compute import Computation
from .paper import PAPER

__all__ = [
    "COUPLING_NEGLIGIBLE",
    "LEGEND",
    "MOMENT_ARM_TOLERANCE",
    "RANGE_TOLERANCE",
    "JumpEvidence",
    "calibrated_to_paper",
    "claims",
    "format_interval",
    "format_intervals",
    "how_checked",
    "stable_jump_claim",
    "summary",
    "verdict_counts",
    "verdict_words",
]

#: Relative tolerance on Conclusion 1's ranges: the calibration target of the
#: reference leg (ERRATA 8).
RANGE_TOLERANCE = 0.05
#: "d1 = t2 ... has little effect": the moment arm is read as constant when it
#: stays within 10 % of the lever over the take-off.
MOMENT_ARM_TOLERANCE = 0.10
#: Eq. (21)'s diagonal K_q is taken as right when the coupling stays below
#: 1 % of sqrt(K11 K22).
COUPLING_NEGLIGIBLE = 0.01
#: A computed identity (Eq. 20's homogeneity, the sign of its derivative) is
#: taken as exact when it holds to this relative level, well above a central
#: difference's rounding and far below any effect the rows report.
_IDENTITY = 1e-6

_TOPIC_TREND = {"knee": "Section 5.2.1", "hip": "Section 5.2.2"}
_NAMES = {"a": "a", "b": "b", "theta_e": "θe"}
_OPPOSITE = {"increases": "decreases", "decreases": "increases"}

#: The words of each verdict in the claims table (and, counted, in the summary).
_WORDS = {"agree": "agree", "disagree": "disagree", "existence_only": "existence only",
          "by_convention": "depends on the convention",
          "by_construction": "consistent by construction",
          "cannot_check": "cannot be checked", "finding": "finding, not a claim"}
#: The same in the summary line, after a count (singular, plural).
_COUNTED = {"agree": ("agree", "agree"), "disagree": ("disagree", "disagree"),
            "existence_only": ("existence only", "existence only"),
            "by_convention": ("depends on the convention", "depend on the convention"),
            "by_construction": ("consistent by construction", "consistent by construction"),
            "cannot_check": ("cannot be checked", "cannot be checked"),
            "finding": ("finding beyond the paper", "findings beyond the paper")}

#: How a method shared by several rows works, written once; a row's "how
#: checked" cell names the entries it uses (:func:`how_checked`).
LEGEND = {
    "input": "The leg file takes this value from the paper, so agreement is not evidence: "
             "consistent by construction on every leg.",
    "calibration": "The reference leg was calibrated to this row (its springs k are "
                   "Conclusion 1's lower ends and its levers fit the upper ends; its segments "
                   "and take-off were chosen for the six trends of Sections 5.2.1-5.2.2 and "
                   "for every a from 0.13 to 0.16 keeping both joints in range; "
                   "examples/calibrate_reference_leg.py, README 'The reference leg and its "
                   "calibration'): consistent by construction on that leg, evidence on any "
                   "other.",
    "range": "stiffness_range over every take-off sample and 0 to p_max; agreement: the "
             "paper form within 5 % at both ends.  The exact form (ERRATA 4) is a finding, not "
             "a target.",
    "moment arm": "'Little effect' is read as |dl/dθ| within 10 % of the lever over the "
                  "take-off; the exact stiffness (ERRATA 4) does not need the simplification.",
    "trend": "Sign of a central difference of the full Jᵀ K_F J at every take-off sample, the "
             "other parameters held: 'increases' needs at least one sample where the stiffness "
             "rises and none where it falls, 'decreases' the reverse (a difference within "
             "rounding counts as flat).",
    "Eq. 20": "Eq. (20) gives K_F the eigenvalues 1/a² and 1/b² (ERRATA 5): a larger a or b "
              "makes dK_F negative semidefinite, so every joint's Jᵀ K_F J falls with a and "
              "with b on any leg at any posture, and scaling a and b together by s scales "
              "K_F by 1/s² (d ln K / d ln a = −2 at a fixed a/b).  A row whose sign follows "
              "from this is consistent by construction: the method builds it in.",
    "interval": "Search over the whole take-off (studies.feasible_intervals) against the "
                "leg's own paper-form range of Section 4.  The paper states the interval as "
                "the range of values that keep the joint in range: its content is that the "
                "paper-form interval nearest the held value has both ends within the paper's "
                "printed resolution (0.01 for a and b, π/32 for θe); that every value of the "
                "paper's interval keeps the joint in range is a sub-check of existence.",
    "simulation": "Simulated in MuJoCo (pamleg.sim.jump.simulate_jump), each jump with the "
                  "ideal impedance controller (joint torques realising the planned K_q) and "
                  "the pam controller (the muscles at the planned pressures).  Stable as "
                  "docs/simulation.md defines it (foot never off the ground longer than "
                  "max_air_after_touchdown after touchdown, no joint limit hit, no trunk "
                  "contact, trunk settled within settle_within); a run that stops (diverges) "
                  "counts as not stable.  Existence: at least one jump under the claimed "
                  "condition lands stably.  Content: jumps under the claimed condition land "
                  "stably more often than jumps without it; when the condition was not "
                  "varied, or the rates are equal, the content is not shown.",
}

_CALIBRATION = ("examples/calibrate_reference_leg.py; README, 'The reference leg and its "
                "calibration'")


def how_checked(claim: Claim) -> str:
    """The "how checked" cell of a row: its own note, then the legend entries it uses.

    Parameters
    ----------
    claim : Claim

    Returns
    -------
    str
        e.g. ``'β from muscle.beta_coefficients.  Legend: input.'``
    """
    refs = ", ".join(claim.legend)
    return "  ".join(x for x in (claim.note, f"Legend: {refs}." if refs else "") if x)


def verdict_counts(claims: Iterable[Claim]) -> dict[str, int]:
    """How many claims have each verdict.

    Parameters
    ----------
    claims : iterable of Claim

    Returns
    -------
    dict of str to int
        Keyed by :data:`pamleg.artifacts.CLAIM_VERDICTS`, in that order:
        ``agree``, ``disagree``, ``existence_only``, ``by_convention``,
        ``by_construction``, ``cannot_check``, ``finding``; the counts add up
        to the number of claims.
    """
    out = dict.fromkeys(CLAIM_VERDICTS, 0)
    for cl in claims:
        out[cl.verdict] += 1
    return out


def summary(counts: dict[str, int]) -> str:
    """The counts in words: ``'3 agree, 2 disagree, 1 existence only, ...'``.

    Parameters
    ----------
    counts : dict of str to int
        From :func:`verdict_counts`.

    Returns
    -------
    str
    """
    return ", ".join(f"{counts[v]} {_COUNTED[v][counts[v] != 1]}" for v in CLAIM_VERDICTS)


def verdict_words(claim: Claim) -> str:
    """The verdict of one claim as the table shows it, e.g. ``'existence only'``.

    Parameters
    ----------
    claim : Claim

    Returns
    -------
    str
    """
    return _WORDS[claim.verdict]


_OUTCOME = {"content": {True: "shown", False: "fails", None: "not shown"},
            "existence": {True: "holds", False: "fails", None: "not measured"},
            "reading": {True: "holds", False: "fails", None: "not decided"},
            "construction": {True: "built in", False: "not built in", None: "not decided"}}


def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]


def _row(topic: str, paper: str, checks: Iterable[Check], note: str = "",
         legend: Iterable[str] = (), context: str = "") -> Claim:
    """A row whose "pamleg computes" cell lists its sub-checks with their outcomes.

    `context` (what was measured, not itself a check) opens the cell.
    """
    checks = tuple(checks)
    if len(checks) == 1 and not checks[0].name and not context:
        computed = checks[0].text
    else:
        computed = "  ".join(
            f"{_cap(ch.name or ch.role)} ({_OUTCOME[ch.role][ch.passed]}): "
            f"{ch.text.rstrip('.')}." for ch in checks)
        if context:
            computed = f"{_cap(context.rstrip('.'))}.  {computed}"
    legend = tuple(legend)
    for key in legend:
        if key not in LEGEND:
            raise KeyError(f"no legend entry {key!r}")
    return Claim(topic, paper, computed, None, note, checks=checks, legend=legend)


def calibrated_to_paper(leg: Leg) -> bool:
    """True if `leg` is the reference leg as far as its calibration goes.

    The reference leg was calibrated to Conclusion 1's ranges and chosen for
    Section 5.2's trends and a-interval (:mod:`pamleg.report.claims`); a leg
    with the same segments, limits, muscles, springs, take-off, body and held
    ellipse inherits that, whatever its ``[landing]``, ``[plan]`` or sweep
    ranges.  pamleg cannot know how any other leg was made, so on it those
    rows count as evidence (agree or disagree).

    Parameters
    ----------
    leg : Leg

    Returns
    -------
    bool
    """
    ref = reference_leg()
    skip = {"landing", "plan", "study", "source"}
    if any(getattr(leg, f.name) != getattr(ref, f.name) for f in fields(ref)
           if f.name not in skip):
        return False
    s, r = leg.study, ref.study
    return s is not None and r is not None and (s.a, s.b, s.theta_e) == (r.a, r.b, r.theta_e)


def _fraction(x: float) -> str:
    """A ratio that is below 1, printed with enough decimals (at least 2) to stay below 1.

    ``0.997`` printed to two decimals reads ``1.00``, full coupling, which
    it is not.
    """
    for digits in range(2, 7):
        text = f"{x:.{digits}f}"
        if x >= 1.0 or float(text) < 1.0:
            return text
    return text


def format_interval(family: Family, iv: Interval) -> str:
    """One interval in words, with units; a clipped end is marked as the sweep's end.

    Parameters
    ----------
    family : Family
    iv : Interval

    Returns
    -------
    str
        e.g. ``'0.0686 to 0.1356 m'``, ``'0.0400 (sweep start) to 0.3600 m (sweep
        end)'`` or ``'84.02° to 95.61° (14.94 to 17.00 π/32)'``: "to" rather than a
        dash, so that a marked end never reads as a bound on the whole interval.
    """
    lo = " (sweep start)" if iv.clipped_lo else ""
    hi = " (sweep end)" if iv.clipped_hi else ""
    if family.parameter == "theta_e":
        step = math.pi / 32
        return (f"{math.degrees(iv.lo):.2f}°{lo} to {math.degrees(iv.hi):.2f}°{hi} "
                f"({iv.lo / step:.2f} to {iv.hi / step:.2f} π/32)")
    return f"{iv.lo:.4f}{lo} to {iv.hi:.4f} m{hi}"


def format_intervals(feas: Feasibility, which: str) -> str:
    """All intervals of `which` (``'knee'``, ``'hip'``, ``'both'``), or 'none in [range]'.

    Parameters
    ----------
    feas : Feasibility
    which : str

    Returns
    -------
    str
    """
    ivs = feas.intervals[which]
    if ivs:
        return "; ".join(format_interval(feas.family, iv) for iv in ivs)
    lo, hi = feas.family.span
    if feas.family.parameter == "theta_e":
        return f"none in {math.degrees(lo):g}° to {math.degrees(hi):g}°"
    return f"none in {lo:g} to {hi:g} m"


def _paper_interval(param: str, lo: float, hi: float) -> str:
    if param == "theta_e":
        def frac(x: float) -> str:
            n = round(x / (math.pi / 32))
            return "π/2" if n == 16 else f"{n}π/32"
        return f"θe from {frac(lo)} to {frac(hi)}"
    return f"{_NAMES[param]} from {lo:g} to {hi:g} (printed as N/m)"


def _built(text: str = "the leg was made to agree") -> Check:
    return Check("construction", True, text, "construction")


def _range_claims(c: Computation, calibrated: bool) -> list[Claim]:
    rng = c.studies.range
    out = []
    for joint in JOINTS:
        plo, phi = PAPER["stiffness_range"][joint]
        lo, hi = rng.bounds(joint, "paper")
        elo, ehi = rng.bounds(joint, "exact")
        ok = abs(lo / plo - 1) <= RANGE_TOLERANCE and abs(hi / phi - 1) <= RANGE_TOLERANCE
        checks = [Check(
            "content", ok,
            f"paper form {lo:.3f}–{hi:.3f} N·m/rad; exact form {elo:.3f}–{ehi:.3f} N·m/rad "
            f"(exact top {100 * (ehi / hi - 1):+.1f} % vs the paper form), over "
            f"{rng.plan.t.size} take-off samples and 0–{rng.pressure[-1] / 1e6:g} MPa")]
        if calibrated:
            checks.append(_built(f"the {joint} spring k is the paper's lower end and the "
                                 "lever was fitted to the upper end"))
        out.append(_row(
            "Section 4, Conclusion 1",
            f"{joint} stiffness over the take-off from {plo:g} to {phi:g} N·m/rad", checks,
            legend=("range",) + (("calibration",) if calibrated else ())))
    return out


def _leg_claims(c: Computation) -> list[Claim]:
    leg, plan = c.leg, c.studies.plan
    out = []
    spans = {j: math.degrees(np.ptp(getattr(leg.limits, j))) for j in JOINTS}
    used = {"knee": math.degrees(np.ptp(plan.knee)), "hip": math.degrees(np.ptp(plan.hip))}
    rom = PAPER["range_of_motion_deg"]
    ok = all(abs(spans[j] - rom[j]) < 0.5 and used[j] <= spans[j] + 1e-9 for j in JOINTS)
    out.append(_row(
        "Section 2", f"knee rotating range {rom['knee']:g}°, hip {rom['hip']:g}°",
        [Check("content", ok, f"leg limits span knee {spans['knee']:.1f}°, hip "
                              f"{spans['hip']:.1f}°; the take-off uses knee "
                              f"{used['knee']:.1f}°, hip {used['hip']:.1f}°"),
         _built("the limits are an input of the leg file ([limits])")],
        "Limits to within 0.5°; the take-off's use is computed.", ("input",)))
    T = float(plan.t[-1] - plan.t[0])
    out.append(_row(
        "Section 2", f"take-off phase {PAPER['takeoff_duration']:g} s",
        [Check("content", math.isclose(T, PAPER["takeoff_duration"]),
               f"take-off planned over {T:g} s ({plan.t.size} samples)"),
         _built("the duration is an input of the leg file ([takeoff] duration)")],
        legend=("input",)))
    pam = leg.pam
    ok = (math.isclose(math.degrees(pam.alpha0), PAPER["alpha0_deg"])
          and math.isclose(pam.d0, PAPER["d0"]))
    out.append(_row(
        "Section 3", f"FESTO PAM: α0 = {PAPER['alpha0_deg']:g}°, d0 = "
        f"{1e3 * PAPER['d0']:g} mm, β1 = 3/tan²α0, β2 = 1/sin²α0",
        [Check("content", ok, f"α0 = {math.degrees(pam.alpha0):g}°, d0 = {1e3 * pam.d0:g} mm: "
                              f"β1 = {pam.beta1:.4f}, β2 = {pam.beta2:.4f}"),
         _built("α0 and d0 are inputs of the leg file ([pam])")],
        "β from muscle.beta_coefficients.", ("input",)))
    # "the change of theta2 has little effect on d1": d1 = t2 in Eqs. (5) and (8).
    for joint, geom, angle, sym in (("knee", leg.knee, plan.knee, "d1 = t2"),
                                    ("hip", leg.hip, plan.hip, "d2 = t4")):
        arm = np.abs(evaluate_joint(geom, pam, angle, 0.0).moment_arm)
        dev = float(np.max(np.abs(arm / geom.arm - 1.0)))
        out.append(_row(
            "Section 4.1" if joint == "knee" else "Section 4.2",
            f"the {joint} angle has little effect on the moment arm ({sym})",
            [Check("content", dev <= MOMENT_ARM_TOLERANCE,
                   f"|dl/dθ| over the take-off {1e3 * arm.min():.1f}–{1e3 * arm.max():.1f} mm "
                   f"vs lever {1e3 * geom.arm:.1f} mm (up to {100 * dev:.0f} % off)")],
            legend=("moment arm",)))
    return out


def _coupling_claim(c: Computation) -> Claim:
    held = c.held
    ratio = held.coupling_ratio
    sw = max(float(np.nanmax(s.coupling_ratio)) for k, s in c.studies.sweeps.items()
             if k in ("a", "b", "theta_e"))
    return _row(
        "Section 5.1, Eq. (21)", "K_q = Jᵀ K_F J is diagonal, diag(A1, A2)/(a²b²)",
        [Check("content", bool(np.nanmax(ratio) < COUPLING_NEGLIGIBLE),
               f"coupling |K12|/√(K11 K22) at the held ellipse {_fraction(ratio.min())}–"
               f"{_fraction(ratio.max())} over the take-off (K12 {held.coupling.min():.2f}–"
               f"{held.coupling.max():.2f} N·m/rad); up to {_fraction(sw)} along the sweeps")],
        f"ERRATA 6: Eq. (21) drops K12; 'diagonal' would need it below "
        f"{100 * COUPLING_NEGLIGIBLE:g} % of √(K11 K22).")


def _eq20_sign(c: Computation, param: str) -> Check:
    """Whether Eq. (20) alone fixes the sign of dK/d`param` (a or b) on any leg.

    The derivative of K_F in a (or b) at the held ellipse is computed by a
    central difference; when its largest eigenvalue is not above rounding,
    it is negative semidefinite and every Jᵀ dK_F J is at most zero.
    """
    st = c.leg.study
    held = {"a": st.a, "b": st.b}
    h = 1e-6 * held[param]
    args = [dict(held, theta_e=st.theta_e) for _ in range(2)]
    args[0][param] += h
    args[1][param] -= h
    dK = (foot_stiffness(**args[0]) - foot_stiffness(**args[1])) / (2 * h)
    eig = np.linalg.eigvalsh(dK)
    scale = float(np.max(np.abs(eig)))
    nsd = bool(eig[-1] <= _IDENTITY * scale)
    return Check("construction", nsd,
                 f"dK_F/d{_NAMES[param]} at the held ellipse has eigenvalues "
                 f"{eig[0]:.4g}, {eig[1]:.3g} N/m per m"
                 + (", negative semidefinite, so the stiffness falls on any leg" if nsd
                    else ", not negative semidefinite"), "Eq. (20)")


def _trend_claims(c: Computation, calibrated: bool) -> list[Claim]:
    out = []
    signs = {p: _eq20_sign(c, p) for p in ("a", "b")}
    for joint in JOINTS:
        for param in ("a", "b", "theta_e"):
            t = c.studies.trends[(param, joint)]
            want = PAPER["trends"][(param, joint)]
            a, b, th = t.family.held
            others = ", ".join(x for p, x in (("a", f"a = {a:g} m"), ("b", f"b = {b:g} m"),
                                              ("theta_e", f"θe = {math.degrees(th):g}°"))
                               if p != param)
            checks = [Check("content", t.direction == want,
                            f"{t.direction}: {t.describe()} (dK/d{_NAMES[param]} at the held "
                            f"point, {others})", "direction")]
            legend = ["trend"]
            # Eq. (20) makes K_F fall with a and with b: the sign is the method's, on any leg
            if param in signs and want == "decreases":
                checks.append(signs[param])
                legend.append("Eq. 20")
            if calibrated:
                checks.append(_built("the segments and take-off were chosen so that this sign "
                                     "holds at the held ellipse"))
                legend.append("calibration")
            out.append(_row(
                _TOPIC_TREND[joint], f"{joint} stiffness {want} as {_NAMES[param]} increases "
                f"(the other two held)", checks, legend=legend))
    return out


def _interval_claims(c: Computation, calibrated: bool) -> list[Claim]:
    out = []
    res = PAPER["resolution"]
    for which in ("knee", "hip", "both"):
        for param in ("a", "b", "theta_e"):
            plo, phi = PAPER["intervals"][(param, which)]
            fe = {cr: c.studies.feasibility[(param, cr)] for cr in ("paper", "exact", "posture")}
            main = fe["paper"].main(which)
            ok = (main is not None and abs(main.lo - plo) <= res[param]
                  and abs(main.hi - phi) <= res[param])
            topic = {"knee": "Section 5.2.1", "hip": "Section 5.2.2",
                     "both": "Section 5.2 (both joints)"}[which]
            who = "both joints" if which == "both" else f"the {which}"
            found = (f"values of {_NAMES[param]} keeping {who} inside this leg's computed "
                     f"stiffness range, paper form: {format_intervals(fe['paper'], which)}; "
                     f"exact form: {format_intervals(fe['exact'], which)}; per posture: "
                     f"{format_intervals(fe['posture'], which)}")
            inside = any(iv.contains(plo) and iv.contains(phi)
                         for iv in fe["paper"].intervals[which])
            near = ("no paper-form interval" if main is None else "the interval nearest the "
                    f"held value {format_interval(fe['paper'].family, main)}")
            checks = [
                Check("content", ok, f"{near}; paper {_paper_interval(param, plo, phi)} at a "
                                     f"resolution of {_res(param)}", "ends"),
                Check("existence", inside, "every value of the paper's interval keeps "
                      f"{who} in range" if inside else "some value of the paper's interval "
                      f"takes {who} out of range", "the paper's interval inside"),
            ]
            legend = ["interval"]
            # The reference leg was chosen so that every a from 0.13 to 0.16 keeps both joints
            # in range (calibrate_reference_leg.py --check).
            if calibrated and (param, which) == ("a", "both"):
                checks.append(_built("the segments and take-off were chosen so that every a "
                                     "of the paper's interval keeps both joints in range"))
                legend.append("calibration")
            out.append(_row(topic, f"the values of {_NAMES[param]} that keep {who} in range "
                            f"are {_paper_interval(param, plo, phi)}", checks, legend=legend,
                            context=f"{found} (grid step {_step(fe['paper'])})"))
    return out


def _step(fe: Feasibility) -> str:
    if fe.family.parameter == "theta_e":
        return f"{math.degrees(fe.grid_step):.3g}°"
    return f"{fe.grid_step:.3g} m"


def _res(param: str) -> str:
    return "π/32" if param == "theta_e" else f"{PAPER['resolution'][param]:g}"


def _ratio_claims(c: Computation) -> list[Claim]:
    s = c.studies
    out = []
    keys = [k for k in s.families if k.startswith("ratio")]
    # At a fixed a/b, stiffness rises as a and b fall.
    dirs = {(k, j): s.trends[(k, j)] for k in keys for j in JOINTS}
    ok = all(t.direction == "decreases" for t in dirs.values())
    detail = "; ".join(f"a/b = {s.families[k].ratio:g}: knee {dirs[(k, 'knee')].direction}, "
                       f"hip {dirs[(k, 'hip')].direction}" for k in keys)
    # Eq. (20) at a fixed a/b: K_F ∝ 1/a², so d ln K / d ln a = -2 on any leg
    dev = max(float(np.max(np.abs(t.relative + 2.0))) for t in dirs.values())
    homog = dev <= _IDENTITY * 1e3
    out.append(_row(
        "Section 5.2.3", "at a fixed a/b, knee and hip stiffness increase as a and b decrease",
        [Check("content", ok, f"dK/da at a = {s.families[keys[0]].held_value:g} m: {detail}",
               "direction"),
         Check("construction", homog,
               f"d ln K / d ln a = −2 to within {dev:.1e} at every sample, knee and hip, "
               "every a/b" if homog else f"d ln K / d ln a departs from −2 by up to {dev:.2g}",
               "Eq. (20)")],
        "Sign at every take-off sample.", ("trend", "Eq. 20")))
    # The hip's increasing trend is larger than the knee's.
    counts = []
    ok = True
    for k in keys:
        dk, dh = np.abs(dirs[(k, "knee")].derivative), np.abs(dirs[(k, "hip")].derivative)
        more = int(np.count_nonzero(dh > dk))
        ok &= more == dk.size
        counts.append(f"a/b = {s.families[k].ratio:g}: |dK_hip/da| > |dK_knee/da| at "
                      f"{more} of {dk.size} samples (median ratio {np.median(dh / dk):.1f})")
    out.append(_row("Section 5.2.3", "the increasing trend of the hip stiffness is larger "
                    "than that of the knee", [Check("content", ok, "; ".join(counts))],
                    "Absolute slopes at the held a, every take-off sample."))
    # Joint stiffness increases with a/b: the paper does not say which of a, b is held.
    r = s.ratio
    fa = {j: r.counts("fixed_a", j) for j in JOINTS}
    fb = {j: r.counts("fixed_b", j) for j in JOINTS}
    n = c.studies.plan.t.size
    st = c.leg.study
    out.append(_row(
        "Section 5.2.3", "the joint stiffness increases with a/b",
        [Check("reading", all(fa[j][0] == n for j in JOINTS),
               f"rises with a/b at knee {fa['knee'][0]}, hip {fa['hip'][0]} of {n} samples",
               f"with a held at {st.a:g} m, b shrinking"),
         Check("reading", all(fb[j][0] == n for j in JOINTS),
               f"rises at knee {fb['knee'][0]}, hip {fb['hip'][0]} and falls at knee "
               f"{fb['knee'][1]}, hip {fb['hip'][1]} of {n} samples",
               f"with b held at {st.b:g} m, a growing")],
        "Rising needs every sample to rise from each ratio to the next; the paper does not "
        "say which semi-axis is held (ERRATA 17)."))
    return out


@dataclass(frozen=True)
class JumpEvidence:
    """What the dynamics measured for a claim about jumping or landing: the simulation's hook.

    Conclusion 2 says that with a/b = 4 and θe = 90° "the leg can achieve
    stable jumping"; Conclusion 3 and Section 6 say a condition gives a
    stable landing.  No static stiffness result settles these.  The
    simulation (:mod:`pamleg.report.dynamics`) builds one of these from its
    measured jumps and passes it as ``claims(c, stable_jump=evidence)``
    (:func:`stable_jump_claim`); without it the row reads "cannot be checked".

    Attributes
    ----------
    stable : bool
        Existence: at least one jump under the claimed condition landed
        stably, by the simulation's documented definition of stable.
    computed : str
        What was measured, for the "pamleg computes" cell, with its numbers.
    how : str
        What is particular to these runs (which runs, the grid), for the "how
        checked" cell; the simulation method itself is the legend entry
        ``'simulation'``.
    with_cause : tuple of int, optional
        ``(stable, runs)`` among the jumps under the claimed condition that
        can be contrasted with `without_cause` (the same controller and scale).
    without_cause : tuple of int, optional
        ``(stable, runs)`` among comparable jumps without the claimed
        condition.  None (or no runs): the condition was not varied, so its
        effect is not shown.

    Raises
    ------
    ValueError
        If `computed` or `how` is empty, `stable` is not a bool, or a count
        pair is not ``0 <= stable <= runs``.
    """

    stable: bool
    computed: str
    how: str
    with_cause: tuple[int, int] | None = None
    without_cause: tuple[int, int] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.stable, bool | np.bool_):
            raise ValueError(f"JumpEvidence.stable must be a bool, got {self.stable!r}")
        if not self.computed.strip() or not self.how.strip():
            raise ValueError("JumpEvidence needs what was measured and how")
        for name in ("with_cause", "without_cause"):
            pair = getattr(self, name)
            if pair is None:
                continue
            if (len(pair) != 2 or not all(isinstance(v, int | np.integer) for v in pair)
                    or not 0 <= pair[0] <= pair[1]):
                raise ValueError(f"JumpEvidence.{name} must be (stable, runs) with "
                                 f"0 <= stable <= runs, got {pair!r}")

    def contrast(self) -> bool | None:
        """Whether the claimed condition lands stably more often than its absence.

        Returns
        -------
        bool or None
            True if the stable fraction with the cause is above the one
            without it, False if below, None if equal or not measured.
        """
        if not self.with_cause or not self.without_cause or not self.with_cause[1] \
                or not self.without_cause[1]:
            return None
        w = self.with_cause[0] / self.with_cause[1]
        wo = self.without_cause[0] / self.without_cause[1]
        return None if w == wo else w > wo

    def checks(self) -> tuple[Check, Check]:
        """The two sub-checks of a dynamics row: existence and the claimed cause's effect.

        Returns
        -------
        tuple of Check
        """
        if self.contrast() is None:
            if self.without_cause and self.without_cause[1]:
                eff = (f"{self.with_cause[0]} of {self.with_cause[1]} jumps with the claimed "
                       f"condition and {self.without_cause[0]} of {self.without_cause[1]} "
                       "without it land stably: the condition makes no difference here")
            else:
                eff = "the claimed condition was not varied, so its effect is not measured"
        else:
            eff = (f"{self.with_cause[0]} of {self.with_cause[1]} jumps with the claimed "
                   f"condition and {self.without_cause[0]} of {self.without_cause[1]} without "
                   "it land stably")
        return (Check("existence", bool(self.stable), self.computed, "stable landing"),
                Check("content", self.contrast(), eff, "the condition's effect"))


def _dynamics_row(topic: str, paper: str, evidence: JumpEvidence, context: str = "") -> Claim:
    """A row judged on the simulation; `context` (static, not a check) closes the cell."""
    row = _row(topic, paper, evidence.checks(), evidence.how, ("simulation",))
    if not context:
        return row
    return replace(row, computed=f"{row.computed}  {_cap(context.rstrip('.'))}.")


def stable_jump_claim(c: Computation, evidence: JumpEvidence | None = None) -> Claim:
    """Conclusion 2's "a/b = 4, θe = 90° gives stable jumping", judged on the dynamics.

    Parameters
    ----------
    c : Computation
    evidence : JumpEvidence, optional
        The simulation's measurement.  Without it the row is "cannot be
        checked": the static search of Fig. 10 (whether some a with a/b = 4
        keeps the take-off's joint stiffness achievable) is shown as context,
        never as the verdict.

    Returns
    -------
    Claim
    """
    paper = "with a/b = 4 and θe = 90° the leg can achieve stable jumping"
    if evidence is not None:
        return _dynamics_row("Conclusion 2", paper, evidence)
    s = c.studies
    want = PAPER["stable_jump"]
    key = next((k for k, f in s.families.items() if f.ratio is not None
                and math.isclose(f.ratio, want["ratio"])
                and math.isclose(f.held[2], want["theta_e"])), None)
    if key is None:
        static = "No static context: the leg's [study] has no a/b = 4 at θe = 90°"
    else:
        fe = {cr: s.feasibility[(key, cr)] for cr in ("paper", "exact", "posture")}
        clipped = any(iv.clipped_hi or iv.clipped_lo for iv in fe["paper"].intervals["both"])
        static = (f"Not simulated.  Static context only: a at a/b = 4 keeping both joints "
                  f"inside this leg's computed stiffness range, paper form "
                  f"{format_intervals(fe['paper'], 'both')}; exact form "
                  f"{format_intervals(fe['exact'], 'both')}; per posture "
                  f"{format_intervals(fe['posture'], 'both')}"
                  + (" (the interval is cut by the sweep's end)" if clipped else ""))
    return _row(
        "Conclusion 2", paper, [Check("existence", None, static)],
        "Needs the dynamics: stable jumping is a property of take-off, flight and landing "
        "with mass, contact and muscles, which `pamleg simulate` and `pamleg landing-study` "
        "measure; a static stiffness interval cannot decide it.  The simulation passes its "
        "result as claims(c, stable_jump=JumpEvidence(...)).")


def _influence_claim(c: Computation) -> Claim:
    """Conclusion 2's "greater influence on the hip": one row, its two readings as sub-checks."""
    s = c.studies
    parts, ok, rel = [], True, []
    for param in ("a", "b", "theta_e"):
        dk = np.abs(s.trends[(param, "knee")].derivative)
        dh = np.abs(s.trends[(param, "hip")].derivative)
        more = int(np.count_nonzero(dh > dk))
        ok &= more == dk.size
        parts.append(f"{_NAMES[param]}: hip more at {more} of {dk.size} samples")
        rk = np.abs(s.trends[(param, "knee")].relative)
        rh = np.abs(s.trends[(param, "hip")].relative)
        rel.append(f"{_NAMES[param]} {int(np.count_nonzero(rh > rk))}")
    plan = s.plan
    J = jacobian(c.leg.segments, plan.knee, plan.hip)  # Eq. (11), (n, 2, 2)
    # K_q,ii = J[:, i]^T K_F J[:, i]: its gradient in K_F is J[:, i] J[:, i]^T, of size |J[:, i]|^2
    weight = np.einsum("nji,nji->ni", J, J)  # (n, 2): knee, hip
    ratio = weight[:, 1] / weight[:, 0]
    return _row(
        "Conclusion 2", "the foot stiffness has a greater influence on the hip stiffness than "
        "on the knee stiffness",
        [Check("reading", ok, "|dK/dparameter| at the held ellipse, " + "; ".join(parts)
               + " (relative d ln K / d ln p larger at the hip at: " + ", ".join(rel)
               + " samples)", "per ellipse parameter, as Section 5.2 sweeps them"),
         Check("reading", bool(np.all(ratio > 1.0)),
               f"|∂K_ii/∂K_F| = |J[:, i]|², hip / knee {ratio.min():.2f}–{ratio.max():.2f} over "
               "the take-off", "per entry of K_F")],
        "The paper does not say what 'influence' measures.  Per parameter: the absolute "
        "slopes at every take-off sample.  Per entry of K_F: K_q,ii = J[:, i]ᵀ K_F J[:, i] "
        "(Eq. 21) has the gradient J[:, i] J[:, i]ᵀ in K_F, of size |J[:, i]|² (the hip's "
        "column spans the whole leg, the knee's the shank).")


def _landing_claims(c: Computation, stable_landing: JumpEvidence | None = None,
                    perpendicular: JumpEvidence | None = None) -> list[Claim]:
    L = c.landing
    e = L.ellipse
    out = []
    kn, hp = np.degrees(L.knee), np.degrees(L.hip)
    xmax = float(np.abs(L.centroid[:, 0]).max())
    ok = bool(np.all(np.diff(kn) > 0) and np.all(np.diff(hp) < 0) and xmax < 1e-5)
    out.append(_row(
        "Section 6, Fig. 11", "five landing states, knee angle increasing and hip decreasing, "
        "the centroid-foot line perpendicular to the ground",
        [Check("content", ok, f"{L.n} states: knee {', '.join(f'{v:.1f}' for v in kn)}°; hip "
                              f"{', '.join(f'{v:.1f}' for v in hp)}°; |centroid x| ≤ "
                              f"{xmax:.1e} m"),
         _built("the postures are an input of the leg file ([landing]), chosen to meet this "
                "statement")],
        "Vertical to within 10 µm.", ("input",)))
    ks, kw = e.principal_stiffness[:, 0], e.principal_stiffness[:, 1]
    dec = bool(np.all(np.diff(ks) < 0) and np.all(np.diff(kw) < 0))
    semi = bool(np.all(np.diff(e.a) < 0) and np.all(np.diff(e.b) < 0))
    out.append(_row(
        "Section 6, Table 1", "from state 1 to 5 the long and short axes gradually decrease",
        [Check("reading", dec, f"stiffest {', '.join(f'{v:.0f}' for v in ks)} N/m, softest "
                               f"{', '.join(f'{v:.0f}' for v in kw)} N/m",
               "principal stiffnesses (Table 1 prints N/m)"),
         Check("reading", semi, f"a {', '.join(f'{v:.3f}' for v in e.a)} m, b "
                                f"{', '.join(f'{v:.3f}' for v in e.b)} m",
               "Eq. (20) semi-axes")],
        "Exact PAM stiffness at the [landing] pressures, K_F = J⁻ᵀ diag(K_q) J⁻¹ (the paper "
        "gives no landing pressures, ERRATA 19; units ERRATA 5)."))
    paper_th = np.array([row[2] for row in PAPER["table1"]])
    tol = float(np.max(np.abs(paper_th - 90.0)))
    th = np.degrees(e.theta_e)
    stiff = np.degrees(L.stiff_angle)
    out.append(_row(
        "Section 6, Table 1", f"the ellipse angles are close to 90° "
        f"({paper_th.min():g}–{paper_th.max():g}°)",
        [Check("reading", bool(np.all(np.abs(th - 90.0) <= tol)),
               f"θe {', '.join(f'{v:.1f}' for v in th)}°", "Eq. (20) θe, its a-axis at −θe"),
         Check("reading", bool(np.all(np.abs(stiff - 90.0) <= tol)),
               f"{', '.join(f'{v:.1f}' for v in stiff)}° from the foot X axis",
               "the direction of the stiffest axis")],
        f"'Close' is the paper's own spread: within {tol:.2f}° of 90°."))
    rq = c.landing_request
    st = c.leg.study
    static = (f"Static context: requesting a = {st.a:g} m, b = {st.b:g} m, θe = "
              f"{math.degrees(st.theta_e):g}° at the landing postures, a diagonal K_q realises "
              f"θe {', '.join(f'{math.degrees(v):.1f}' for v in rq.realised.theta_e)}° (K_F off "
              f"by {100 * rq.error.min():.0f}–{100 * rq.error.max():.0f} %); the PAMs at the "
              f"[landing] pressures give θe {', '.join(f'{v:.1f}' for v in th)}°")
    paper = "when the ellipse angle is close to 90° the leg can land stably"
    if stable_landing is not None:
        out.append(_dynamics_row("Conclusion 3", paper, stable_landing, context=static))
    else:
        out.append(_row(
            "Conclusion 3", paper, [Check("existence", None, static)],
            "Stability needs the dynamics (`pamleg simulate`; the report passes its grid as "
            "claims(c, stable_landing=JumpEvidence(...))).  What is checked statically is "
            "whether a leg with one PAM per joint can realise θe = 90° at all (ERRATA 6)."))
    paper = ("when the line from the centroid to the foot is perpendicular to the contact "
             "surface the leg can land stably")
    if perpendicular is not None:
        out.append(_dynamics_row("Section 6", paper, perpendicular))
    else:
        out.append(_row(
            "Section 6", paper,
            [Check("existence", None, f"the [landing] postures put the centroid above the foot "
                                      f"(|centroid x| ≤ {xmax:.1e} m); no landing simulated")],
            "Needs the dynamics: claims(c, perpendicular=JumpEvidence(...)) from simulated "
            "landings."))
    tab = np.array(PAPER["table1"])
    out.append(_row(
        "Section 6, Table 1", f"a {tab[:, 0].min():g}–{tab[:, 0].max():g} N/m, b "
        f"{tab[:, 1].min():g}–{tab[:, 1].max():g} N/m (a/b {np.min(tab[:, 0] / tab[:, 1]):.1f}"
        f"–{np.max(tab[:, 0] / tab[:, 1]):.1f})",
        [Check("content", None, f"principal stiffnesses {kw.min():.0f}–{ks.max():.0f} N/m, "
                                f"stiffest/softest {np.min(ks / kw):.1f}–"
                                f"{np.max(ks / kw):.1f}")],
        "Not comparable: the paper gives neither the geometry nor the landing pressures, and "
        "its units do not fit Eq. (20) (ERRATA 5)."))
    return out


def claims(c: Computation, *, stable_jump: JumpEvidence | None = None,
           stable_landing: JumpEvidence | None = None,
           perpendicular: JumpEvidence | None = None) -> list[Claim]:
    """Every numeric or directional claim of the paper, checked against `c`.

    Parameters
    ----------
    c : Computation
    stable_jump : JumpEvidence, optional
        The simulation's evidence for Conclusion 2's stable jump
        (:func:`stable_jump_claim`); without it that row cannot be checked.
    stable_landing : JumpEvidence, optional
        The simulation's evidence for Conclusion 3 ("θe close to 90° gives a
        stable landing"); without it that row cannot be checked.
    perpendicular : JumpEvidence, optional
        The simulation's evidence for Section 6 ("the centroid-foot line
        perpendicular to the ground gives a stable landing"); without it that
        row cannot be checked.

    Returns
    -------
    list of Claim
        In the paper's order, one row per claim; each row's verdict
        (:attr:`pamleg.artifacts.Claim.verdict`) is derived from its
        sub-checks by the rules of docs/claims.md.
    """
    calibrated = calibrated_to_paper(c.leg)
    out = _leg_claims(c) + _range_claims(c, calibrated)
    out.append(_coupling_claim(c))
    out += _trend_claims(c, calibrated)
    out += _interval_claims(c, calibrated)
    out += _ratio_claims(c)
    out.append(stable_jump_claim(c, stable_jump))
    out.append(_influence_claim(c))
    out += _landing_claims(c, stable_landing, perpendicular)
    return out
