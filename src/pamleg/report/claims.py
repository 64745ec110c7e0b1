"""The claims table: each numeric or directional claim of the paper beside pamleg's result.

Every "pamleg computes" cell and every verdict is formatted from a
:class:`~pamleg.report.compute.Computation`; the only numbers typed here are
the paper's, quoted from :data:`pamleg.report.paper.PAPER`, and the stated
tolerances below.

Verdicts (:attr:`pamleg.artifacts.Claim.verdict`): *agree*, *disagree*,
*cannot be checked*, and *consistent by construction* for a row the leg was
made to agree with, which is not counted as agreement.  On the reference leg
(:func:`calibrated_to_paper`) those are the rows its calibration fitted or
chose it for (README, "The reference leg and its calibration";
``examples/calibrate_reference_leg.py --check`` verifies each): Conclusion 1's
ranges (the springs ``k`` are their lower ends, the levers fit their upper
ends), the six trends of Sections 5.2.1-5.2.2 and "every a from 0.13 to 0.16
keeps both joints in range".  On every leg, the rows that compare an input of
the leg file with the paper's own value (the joint ranges and the take-off
time of Section 2, the FESTO data of Section 3, the landing postures of
Section 6) are consistent by construction too.

Conclusion 2's stable jump, Conclusion 3's stable landing near θe = 90° and
Section 6's perpendicular centroid-foot line are claims about dynamics: their
rows are "cannot be checked" unless the simulation's evidence is passed in
(:class:`JumpEvidence`, ``claims(c, stable_jump=..., stable_landing=...,
perpendicular=...)``; :mod:`pamleg.report.dynamics` measures it for the report).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, fields

import numpy as np

from ..artifacts import CLAIM_VERDICTS, Claim
from ..joint import evaluate_joint
from ..kinematics import jacobian
from ..leg import Leg, reference_leg
from ..studies import JOINTS, Family, Feasibility, Interval
from .compute import Computation
from .paper import PAPER

__all__ = [
    "COUPLING_NEGLIGIBLE",
    "MOMENT_ARM_TOLERANCE",
    "RANGE_TOLERANCE",
    "JumpEvidence",
    "calibrated_to_paper",
    "claims",
    "format_interval",
    "format_intervals",
    "stable_jump_claim",
    "summary",
    "verdict_counts",
    "verdict_words",
]

#: Relative tolerance on Conclusion 1's ranges: the calibration target of the
#: reference leg (issue 3, ERRATA 8).
RANGE_TOLERANCE = 0.05
#: "d1 = t2 ... has little effect": the moment arm is read as constant when it
#: stays within 10 % of the lever over the take-off.
MOMENT_ARM_TOLERANCE = 0.10
#: Eq. (21)'s diagonal K_q is taken as right when the coupling stays below
#: 1 % of sqrt(K11 K22).
COUPLING_NEGLIGIBLE = 0.01

_TOPIC_TREND = {"knee": "Section 5.2.1", "hip": "Section 5.2.2"}
_NAMES = {"a": "a", "b": "b", "theta_e": "θe"}
_OPPOSITE = {"increases": "decreases", "decreases": "increases"}

#: The words of each verdict in the summary line and the claims table.
_WORDS = {"agree": "agree", "disagree": "disagree", "cannot_check": "cannot be checked",
          "by_construction": "consistent by construction"}

_CALIBRATION = ("examples/calibrate_reference_leg.py; README, 'The reference leg and its "
                "calibration'")
_BY_INPUT = ("Consistent by construction: the leg file takes this from the paper, so "
             "agreement is not evidence.")


def verdict_counts(claims: Iterable[Claim]) -> dict[str, int]:
    """How many claims have each verdict.

    Parameters
    ----------
    claims : iterable of Claim

    Returns
    -------
    dict of str to int
        Keyed by :data:`pamleg.artifacts.CLAIM_VERDICTS`, in that order:
        ``agree``, ``disagree``, ``cannot_check``, ``by_construction``; the
        counts add up to the number of claims.
    """
    out = dict.fromkeys(CLAIM_VERDICTS, 0)
    for cl in claims:
        out[cl.verdict] += 1
    return out


def summary(counts: dict[str, int]) -> str:
    """The counts in words: ``'3 agree, 2 disagree, 1 cannot be checked, 4 consistent ...'``.

    Parameters
    ----------
    counts : dict of str to int
        From :func:`verdict_counts`.

    Returns
    -------
    str
    """
    return ", ".join(f"{counts[v]} {_WORDS[v]}" for v in CLAIM_VERDICTS)


def verdict_words(claim: Claim) -> str:
    """The verdict of one claim as the table shows it, e.g. ``'consistent by construction'``.

    Parameters
    ----------
    claim : Claim

    Returns
    -------
    str
    """
    return {"agree": "yes", "disagree": "no", "cannot_check": "cannot check",
            "by_construction": _WORDS["by_construction"]}[claim.verdict]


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


def _range_claims(c: Computation, calibrated: bool) -> list[Claim]:
    rng = c.studies.range
    out = []
    for joint in JOINTS:
        plo, phi = PAPER["stiffness_range"][joint]
        lo, hi = rng.bounds(joint, "paper")
        elo, ehi = rng.bounds(joint, "exact")
        ok = abs(lo / plo - 1) <= RANGE_TOLERANCE and abs(hi / phi - 1) <= RANGE_TOLERANCE
        out.append(Claim(
            "Section 4, Conclusion 1",
            f"{joint} stiffness over the take-off from {plo:g} to {phi:g} N·m/rad",
            f"paper form {lo:.3f}–{hi:.3f} N·m/rad; exact form {elo:.3f}–{ehi:.3f} N·m/rad "
            f"(exact top {100 * (ehi / hi - 1):+.1f} % vs the paper form)",
            ok,
            f"stiffness_range over {rng.plan.t.size} take-off samples and "
            f"0–{rng.pressure[-1] / 1e6:g} MPa; agreement: paper form within "
            f"{100 * RANGE_TOLERANCE:g} %.  The exact form (ERRATA 4) is a finding, not a target."
            + (f"  Consistent by construction: the leg's spring k is the paper's lower end "
               f"and its lever was fitted to the upper end ({_CALIBRATION})."
               if calibrated else ""),
            calibrated))
    return out


def _leg_claims(c: Computation) -> list[Claim]:
    leg, plan = c.leg, c.studies.plan
    out = []
    spans = {j: math.degrees(np.ptp(getattr(leg.limits, j))) for j in JOINTS}
    used = {"knee": math.degrees(np.ptp(plan.knee)), "hip": math.degrees(np.ptp(plan.hip))}
    rom = PAPER["range_of_motion_deg"]
    ok = all(abs(spans[j] - rom[j]) < 0.5 and used[j] <= spans[j] + 1e-9 for j in JOINTS)
    out.append(Claim(
        "Section 2", f"knee rotating range {rom['knee']:g}°, hip {rom['hip']:g}°",
        f"leg limits span knee {spans['knee']:.1f}°, hip {spans['hip']:.1f}°; the take-off "
        f"uses knee {used['knee']:.1f}°, hip {used['hip']:.1f}°", ok,
        "The limits are an input of the leg file; the take-off's use is computed.  "
        + _BY_INPUT, True))
    T = float(plan.t[-1] - plan.t[0])
    out.append(Claim("Section 2", f"take-off phase {PAPER['takeoff_duration']:g} s",
                     f"take-off planned over {T:g} s ({plan.t.size} samples)",
                     math.isclose(T, PAPER["takeoff_duration"]),
                     "An input of the leg file ([takeoff] duration).  " + _BY_INPUT,
                     True))
    pam = leg.pam
    ok = (math.isclose(math.degrees(pam.alpha0), PAPER["alpha0_deg"])
          and math.isclose(pam.d0, PAPER["d0"]))
    out.append(Claim(
        "Section 3", f"FESTO PAM: α0 = {PAPER['alpha0_deg']:g}°, d0 = "
        f"{1e3 * PAPER['d0']:g} mm, β1 = 3/tan²α0, β2 = 1/sin²α0",
        f"α0 = {math.degrees(pam.alpha0):g}°, d0 = {1e3 * pam.d0:g} mm: β1 = {pam.beta1:.4f}, "
        f"β2 = {pam.beta2:.4f}", ok,
        "Inputs of the leg file; β from muscle.beta_coefficients.  " + _BY_INPUT, True))
    # "the change of theta2 has little effect on d1": d1 = t2 in Eqs. (5) and (8).
    for joint, geom, angle, sym in (("knee", leg.knee, plan.knee, "d1 = t2"),
                                    ("hip", leg.hip, plan.hip, "d2 = t4")):
        arm = np.abs(evaluate_joint(geom, pam, angle, 0.0).moment_arm)
        dev = float(np.max(np.abs(arm / geom.arm - 1.0)))
        out.append(Claim(
            "Section 4.1" if joint == "knee" else "Section 4.2",
            f"the {joint} angle has little effect on the moment arm ({sym})",
            f"|dl/dθ| over the take-off {1e3 * arm.min():.1f}–{1e3 * arm.max():.1f} mm vs "
            f"lever {1e3 * geom.arm:.1f} mm (up to {100 * dev:.0f} % off)",
            dev <= MOMENT_ARM_TOLERANCE,
            f"'little effect' read as within {100 * MOMENT_ARM_TOLERANCE:g} % of the lever; "
            "the exact stiffness (ERRATA 4) does not need the simplification."))
    return out


def _coupling_claim(c: Computation) -> Claim:
    held = c.held
    ratio = held.coupling_ratio
    sw = max(float(np.nanmax(s.coupling_ratio)) for k, s in c.studies.sweeps.items()
             if k in ("a", "b", "theta_e"))
    return Claim(
        "Section 5.1, Eq. (21)", "K_q = Jᵀ K_F J is diagonal, diag(A1, A2)/(a²b²)",
        f"coupling |K12|/√(K11 K22) at the held ellipse {_fraction(ratio.min())}–"
        f"{_fraction(ratio.max())} over the take-off (K12 {held.coupling.min():.2f}–"
        f"{held.coupling.max():.2f} N·m/rad); up to {_fraction(sw)} along the sweeps",
        bool(np.nanmax(ratio) < COUPLING_NEGLIGIBLE),
        f"ERRATA 6: Eq. (21) drops K12; 'diagonal' would need it below "
        f"{100 * COUPLING_NEGLIGIBLE:g} % of √(K11 K22).")


def _trend_claims(c: Computation, calibrated: bool) -> list[Claim]:
    verb = {"increases": "rises", "decreases": "falls"}
    out = []
    for joint in JOINTS:
        for param in ("a", "b", "theta_e"):
            t = c.studies.trends[(param, joint)]
            want = PAPER["trends"][(param, joint)]
            a, b, th = t.family.held
            others = ", ".join(x for p, x in (("a", f"a = {a:g} m"), ("b", f"b = {b:g} m"),
                                              ("theta_e", f"θe = {math.degrees(th):g}°"))
                               if p != param)
            out.append(Claim(
                _TOPIC_TREND[joint], f"{joint} stiffness {want} as {_NAMES[param]} increases "
                f"(the other two held)",
                f"{t.direction}: {t.describe()} (dK/d{_NAMES[param]} at the held point, {others})",
                t.direction == want,
                "Sign of a central difference of the full Jᵀ K_F J at every take-off sample; "
                f"'{want}' needs at least one sample where the stiffness {verb[want]} and none "
                f"where it {verb[_OPPOSITE[want]]} (a difference within rounding counts as "
                "flat)."
                + (f"  Consistent by construction: the leg's segments and take-off were chosen "
                   f"so that this sign holds at the held ellipse ({_CALIBRATION})."
                   if calibrated else ""),
                calibrated))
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
            found = (f"{_NAMES[param]} keeping {who} inside this leg's computed stiffness "
                     f"range, paper form: {format_intervals(fe['paper'], which)}; exact form: "
                     f"{format_intervals(fe['exact'], which)}; per posture: "
                     f"{format_intervals(fe['posture'], which)}")
            inside = any(iv.contains(plo) and iv.contains(phi)
                         for iv in fe["paper"].intervals[which])
            # The reference leg was chosen so that every a from 0.13 to 0.16 keeps both joints
            # in range (calibrate_reference_leg.py --check).
            built = calibrated and (param, which) == ("a", "both")
            out.append(Claim(
                topic, f"every value of {_paper_interval(param, plo, phi)} keeps {who} in "
                "range", found, inside,
                f"Search over the whole take-off (studies.feasible_intervals, grid step "
                f"{_step(fe['paper'])}) against the leg's own paper-form range of Section 4; "
                "agreement: one paper-form feasible interval holds the paper's whole interval."
                + (f"  Consistent by construction: the leg's segments and take-off were chosen "
                   f"so that this holds ({_CALIBRATION})." if built else ""), built))
            out.append(Claim(
                topic, f"{_paper_interval(param, plo, phi)} is the whole feasible range for "
                f"{who} (outside it {'a joint' if which == 'both' else who} leaves range)",
                found, ok,
                f"Same search; agreement: the paper-form interval nearest the held value has "
                f"both ends within the paper's printed resolution ({_res(param)})."))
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
    out.append(Claim("Section 5.2.3", "at a fixed a/b, knee and hip stiffness increase as a "
                     "and b decrease", f"dK/da at a = {s.families[keys[0]].held_value:g} m: "
                     f"{detail}", ok, "Sign at every take-off sample."))
    # The hip's increasing trend is larger than the knee's.
    counts = []
    ok = True
    for k in keys:
        dk, dh = np.abs(dirs[(k, "knee")].derivative), np.abs(dirs[(k, "hip")].derivative)
        more = int(np.count_nonzero(dh > dk))
        ok &= more == dk.size
        counts.append(f"a/b = {s.families[k].ratio:g}: |dK_hip/da| > |dK_knee/da| at "
                      f"{more} of {dk.size} samples (median ratio {np.median(dh / dk):.1f})")
    out.append(Claim("Section 5.2.3", "the increasing trend of the hip stiffness is larger "
                     "than that of the knee", "; ".join(counts), ok,
                     "Absolute slopes at the held a, every take-off sample."))
    # Joint stiffness increases with a/b.
    r = s.ratio
    fa = {j: r.counts("fixed_a", j) for j in JOINTS}
    fb = {j: r.counts("fixed_b", j) for j in JOINTS}
    n = c.studies.plan.t.size
    ok = all(fa[j][0] == n for j in JOINTS)
    st = c.leg.study
    out.append(Claim(
        "Section 5.2.3", "the joint stiffness increases with a/b",
        f"a held at {st.a:g} m: rises with a/b at knee {fa['knee'][0]}, hip {fa['hip'][0]} of "
        f"{n} samples; b held at {st.b:g} m: falls at knee {fb['knee'][1]}, hip "
        f"{fb['hip'][1]} of {n}",
        ok, "True with a held (b shrinks), the opposite with b held: the paper does not say "
        "which is held (ERRATA 17)."))
    return out


@dataclass(frozen=True)
class JumpEvidence:
    """What the dynamics measured for Conclusion 2's stable jump: the hook for the simulation.

    Conclusion 2 says that with a/b = 4 and θe = 90° "the leg can achieve
    stable jumping": a claim about take-off, flight and landing that no static
    stiffness result can settle.  The simulation (``pamleg simulate``,
    ``pamleg landing-study``) builds one of these from its measured jump and
    passes it as ``claims(c, stable_jump=evidence)``
    (:func:`stable_jump_claim`); without it the row reads "cannot be checked".

    Attributes
    ----------
    stable : bool
        The verdict: the leg jumped and landed stably with a/b = 4, θe = 90°,
        by the simulation's documented definition of stable.
    computed : str
        What was measured, for the "pamleg computes" cell (e.g. the landing
        study's result at a/b = 4, θe = 90°, with its numbers).
    how : str
        How it was measured, for the "how checked" cell (controller, grid,
        the definition of stable).

    Raises
    ------
    ValueError
        If `computed` or `how` is empty, or `stable` is not a bool.
    """

    stable: bool
    computed: str
    how: str

    def __post_init__(self) -> None:
        if not isinstance(self.stable, bool | np.bool_):
            raise ValueError(f"JumpEvidence.stable must be a bool, got {self.stable!r}")
        if not self.computed.strip() or not self.how.strip():
            raise ValueError("JumpEvidence needs what was measured and how")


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
        return Claim("Conclusion 2", paper, evidence.computed, bool(evidence.stable),
                     evidence.how)
    s = c.studies
    want = PAPER["stable_jump"]
    key = next((k for k, f in s.families.items() if f.ratio is not None
                and math.isclose(f.ratio, want["ratio"])
                and math.isclose(f.held[2], want["theta_e"])), None)
    if key is None:
        static = "no static context: the leg's [study] has no a/b = 4 at θe = 90°"
    else:
        fe = {cr: s.feasibility[(key, cr)] for cr in ("paper", "exact", "posture")}
        clipped = any(iv.clipped_hi or iv.clipped_lo for iv in fe["paper"].intervals["both"])
        static = (f"not simulated.  Static context only: a at a/b = 4 keeping both joints "
                  f"inside this leg's computed stiffness range, paper form "
                  f"{format_intervals(fe['paper'], 'both')}; exact form "
                  f"{format_intervals(fe['exact'], 'both')}; per posture "
                  f"{format_intervals(fe['posture'], 'both')}"
                  + (" (the interval is cut by the sweep's end)" if clipped else ""))
    return Claim(
        "Conclusion 2", paper, static, None,
        "Needs the dynamics: stable jumping is a property of take-off, flight and landing "
        "with mass, contact and muscles, which `pamleg simulate` and `pamleg landing-study` "
        "measure (issue 10); a static stiffness interval cannot decide it.  The simulation "
        "passes its result as claims(c, stable_jump=JumpEvidence(...)).")


def _influence_claim(c: Computation) -> Claim:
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
    return Claim(
        "Conclusion 2", "the foot stiffness has a greater influence on the hip stiffness than "
        "on the knee stiffness", "|dK/dparameter| at the held ellipse: " + "; ".join(parts),
        ok, "Absolute sensitivities at every take-off sample.  Relative (d ln K / d ln p) "
        "sensitivity larger at the hip at: " + ", ".join(rel) + " samples.")


def _weight_claim(c: Computation) -> Claim:
    plan = c.studies.plan
    J = jacobian(c.leg.segments, plan.knee, plan.hip)  # Eq. (11), (n, 2, 2)
    # K_q,ii = J[:, i]^T K_F J[:, i]: its gradient in K_F is J[:, i] J[:, i]^T, of size |J[:, i]|^2
    weight = np.einsum("nji,nji->ni", J, J)  # (n, 2): knee, hip
    ratio = weight[:, 1] / weight[:, 0]
    return Claim(
        "Conclusion 2", "the foot stiffness has a greater influence on the hip stiffness than "
        "on the knee stiffness",
        f"weight of K_F on each joint, |∂K_ii/∂K_F| = |J[:, i]|²: hip / knee "
        f"{ratio.min():.2f}–{ratio.max():.2f} over the take-off",
        bool(np.all(ratio > 1.0)),
        "K_q,ii = J[:, i]ᵀ K_F J[:, i] (Eq. 21), whose gradient in K_F is J[:, i] J[:, i]ᵀ: "
        "the foot stiffness weighs on a joint by the squared length of its Jacobian column "
        "(the hip's spans the whole leg, the knee's the shank).  Per ellipse parameter the "
        "answer differs (the row above).")


def _landing_claims(c: Computation, stable_landing: JumpEvidence | None = None,
                    perpendicular: JumpEvidence | None = None) -> list[Claim]:
    L = c.landing
    e = L.ellipse
    out = []
    kn, hp = np.degrees(L.knee), np.degrees(L.hip)
    xmax = float(np.abs(L.centroid[:, 0]).max())
    ok = bool(np.all(np.diff(kn) > 0) and np.all(np.diff(hp) < 0) and xmax < 1e-5)
    out.append(Claim(
        "Section 6, Fig. 11", "five landing states, knee angle increasing and hip decreasing, "
        "the centroid-foot line perpendicular to the ground",
        f"{L.n} states: knee {', '.join(f'{v:.1f}' for v in kn)}°; hip "
        f"{', '.join(f'{v:.1f}' for v in hp)}°; |centroid x| ≤ {xmax:.1e} m",
        ok, "The postures are an input ([landing]); vertical to within 10 µm is checked.  "
        "Consistent by construction: the leg file's postures were chosen to meet this "
        "statement, so agreement is not evidence.", True))
    ks, kw = e.principal_stiffness[:, 0], e.principal_stiffness[:, 1]
    dec = bool(np.all(np.diff(ks) < 0) and np.all(np.diff(kw) < 0))
    semi = ("decrease" if np.all(np.diff(e.a) < 0) and np.all(np.diff(e.b) < 0) else "do not "
            "both decrease")
    out.append(Claim(
        "Section 6, Table 1", "from state 1 to 5 the long and short axes gradually decrease",
        f"principal stiffnesses: stiffest {', '.join(f'{v:.0f}' for v in ks)} N/m, softest "
        f"{', '.join(f'{v:.0f}' for v in kw)} N/m; Eq. (20) semi-axes a "
        f"{', '.join(f'{v:.3f}' for v in e.a)} m, b {', '.join(f'{v:.3f}' for v in e.b)} m "
        f"({semi})", dec,
        "Exact PAM stiffness at the [landing] pressures, K_F = J⁻ᵀ diag(K_q) J⁻¹.  Judged on "
        "the principal stiffnesses (Table 1 prints N/m, ERRATA 5)."))
    paper_th = np.array([row[2] for row in PAPER["table1"]])
    tol = float(np.max(np.abs(paper_th - 90.0)))
    th = np.degrees(e.theta_e)
    stiff = np.degrees(L.stiff_angle)
    near = bool(np.all(np.abs(stiff - 90.0) <= tol) or np.all(np.abs(th - 90.0) <= tol))
    out.append(Claim(
        "Section 6, Table 1", f"the ellipse angles are close to 90° "
        f"({paper_th.min():g}–{paper_th.max():g}°)",
        f"Eq. (20) θe {', '.join(f'{v:.1f}' for v in th)}°; stiffest direction "
        f"{', '.join(f'{v:.1f}' for v in stiff)}° from the foot X axis", near,
        f"'Close' is the paper's own spread: within {tol:.2f}° of 90°, in either reading "
        "(Eq. 20's a-axis at −θe, or the direction of the stiffest axis)."))
    rq = c.landing_request
    st = c.leg.study
    static = (f"requesting a = {st.a:g} m, b = {st.b:g} m, θe = {math.degrees(st.theta_e):g}° "
              f"at the landing postures, a diagonal K_q realises θe "
              f"{', '.join(f'{math.degrees(v):.1f}' for v in rq.realised.theta_e)}° (K_F off by "
              f"{100 * rq.error.min():.0f}–{100 * rq.error.max():.0f} %); the PAMs at the "
              f"[landing] pressures give θe {', '.join(f'{v:.1f}' for v in th)}°")
    paper = "when the ellipse angle is close to 90° the leg can land stably"
    if stable_landing is not None:
        out.append(Claim("Conclusion 3", paper, f"{stable_landing.computed}  (Static "
                         f"context: {static}.)", bool(stable_landing.stable),
                         stable_landing.how))
    else:
        out.append(Claim(
            "Conclusion 3", paper, static, None,
            "Stability needs the dynamics (`pamleg simulate`; the report passes its grid as "
            "claims(c, stable_landing=JumpEvidence(...))).  What is checked statically is "
            "whether a leg with one PAM per joint can realise θe = 90° at all (ERRATA 6)."))
    paper = ("when the line from the centroid to the foot is perpendicular to the contact "
             "surface the leg can land stably")
    if perpendicular is not None:
        out.append(Claim("Section 6", paper, perpendicular.computed,
                         bool(perpendicular.stable), perpendicular.how))
    else:
        out.append(Claim(
            "Section 6", paper, f"the [landing] postures put the centroid above the foot "
            f"(|centroid x| ≤ {xmax:.1e} m); no landing simulated", None,
            "Needs the dynamics: claims(c, perpendicular=JumpEvidence(...)) from simulated "
            "landings."))
    tab = np.array(PAPER["table1"])
    out.append(Claim(
        "Section 6, Table 1", f"a {tab[:, 0].min():g}–{tab[:, 0].max():g} N/m, b "
        f"{tab[:, 1].min():g}–{tab[:, 1].max():g} N/m (a/b {np.min(tab[:, 0] / tab[:, 1]):.1f}"
        f"–{np.max(tab[:, 0] / tab[:, 1]):.1f})",
        f"principal stiffnesses {kw.min():.0f}–{ks.max():.0f} N/m, stiffest/softest "
        f"{np.min(ks / kw):.1f}–{np.max(ks / kw):.1f}", None,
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
        In the paper's order; ``agrees`` is None where pamleg cannot check,
        ``by_construction`` True where the leg was made to agree
        (:func:`calibrated_to_paper`).
    """
    calibrated = calibrated_to_paper(c.leg)
    out = _leg_claims(c) + _range_claims(c, calibrated)
    out.append(_coupling_claim(c))
    out += _trend_claims(c, calibrated)
    out += _interval_claims(c, calibrated)
    out += _ratio_claims(c)
    out.append(stable_jump_claim(c, stable_jump))
    out += [_influence_claim(c), _weight_claim(c)]
    out += _landing_claims(c, stable_landing, perpendicular)
    return out
