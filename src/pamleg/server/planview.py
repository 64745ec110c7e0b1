"""``/api/plan-view``: what the page draws of a take-off plan, compact.

The page redraws after every move of the ellipse's sliders (``a``, ``b``,
``θe``); it needs the plan's curves over the take-off samples and, at the
sample shown, the target and the muscles' state.  :func:`plan_view` picks
those out of the answer of ``/api/plan`` (``pamleg plan --json``, computed by
the command's own function: no second physics here), as flat arrays over the
samples, every float rounded to :data:`DIGITS` significant digits, nulls kept
where the plan has them.  The numbers at the sample (``at``) are the answers
of ``/api/ellipse-to-joint`` and ``/api/stiffness`` themselves, unrounded.
docs/explore.md lists every key with its units.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["DIGITS", "parse_sample", "plan_view", "reason_texts", "rounded",
           "sample_posture_deg"]

#: Significant digits of the view's floats (a relative rounding of at most 5e-6).
DIGITS = 6


def rounded(values: Sequence[float | None], digits: int = DIGITS) -> list[float | None]:
    """`values` rounded to `digits` significant digits, None kept.

    Parameters
    ----------
    values : sequence of float or None
        Finite numbers (JSON-ready), or None where a result has none.
    digits : int
        Significant digits kept.

    Returns
    -------
    list of float or None
        Each the float nearest to its rounded decimal, so that JSON prints at
        most `digits` digits: the integer ``rint(x 10^k)`` divided by the exact
        power ``10^k`` (multiplied by ``10^-k`` for ``k < 0``), correctly
        rounded; where ``|k| > 22`` (``10^k`` not exact) by ``format``.
    """
    x = np.array([math.nan if v is None else v for v in values], dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = digits - 1 - np.floor(np.log10(np.abs(x)))           # x 10^k has `digits` digits
    k = np.where(np.isfinite(k), k, 0.0)                          # 0 and None: as they are
    exact = np.abs(k) <= 22                                       # 10^k a float exactly
    up, down = exact & (k >= 0), exact & (k < 0)
    y = x.copy()
    y[up] = np.rint(x[up] * 10.0 ** k[up]) / 10.0 ** k[up]
    y[down] = np.rint(x[down] / 10.0 ** -k[down]) * 10.0 ** -k[down]
    out = y.tolist()
    fmt = f".{digits}g"
    for i in np.flatnonzero(~exact):
        out[i] = float(format(x[i], fmt))
    return [None if v is None else r for v, r in zip(values, out, strict=True)]


def parse_sample(values: Sequence[str]) -> int | None:
    """The ``sample`` key of a query: a sample index, or None when not given.

    Parameters
    ----------
    values : sequence of str
        The values of every ``sample`` pair of the query.

    Returns
    -------
    int or None

    Raises
    ------
    ValueError
        One line: the key given twice, or a value that is not a whole number
        from 0.
    """
    if not values:
        return None
    if len(values) > 1:
        raise ValueError("sample: given more than once")
    text = values[0].strip()
    if not (text.isascii() and text.isdigit()):
        raise ValueError(f"sample: expected a sample index (a whole number from 0), "
                         f"got {values[0][:40]!r}")
    return int(text)


def reason_texts(plan: Mapping[str, Any]) -> tuple[list[str], list[str]]:
    """The plan's reasons as the page shows them: one per sample, one per run.

    Parameters
    ----------
    plan : mapping
        The answer of ``/api/plan``: ``reason`` per joint ({joint: [label]},
        the ``[knee]``/``[hip]`` layout) or per sample ([label], a muscle
        set), and ``infeasible`` (runs of samples).

    Returns
    -------
    per_sample : list of str
        ``"ok"``, or the joints' labels (``"hip above-p-max"``), or the
        label with its run's explanation (``"coupling-sign: the requested
        ..."``).
    runs : list of str
        Each run of infeasible samples: its explanation (``why``), else
        ``"<joint> <reason> samples <first>-<last>"``.
    """
    reason, runs = plan["reason"], plan["infeasible"]
    if isinstance(reason, Mapping):   # per joint
        n = len(next(iter(reason.values()), []))
        per_sample = [", ".join(f"{j} {v[i]}" for j, v in reason.items() if v[i] != "ok")
                      or "ok" for i in range(n)]
    else:                             # per sample, with the run's explanation
        why = [""] * len(reason)
        for r in runs:
            if isinstance(r, Mapping) and r.get("samples") and r.get("why"):
                for i in range(r["samples"][0], r["samples"][1] + 1):
                    why[i] = why[i] or r["why"]
        per_sample = [f"{label}: {w}" if w and label != "ok" else label
                      for label, w in zip(reason, why, strict=True)]
    texts = [r if isinstance(r, str) else r.get("why") or
             f"{r.get('joint') or r.get('muscle') or ''} {r.get('reason', '')} samples "
             f"{r['samples'][0]}-{r['samples'][1]}" for r in runs]
    return per_sample, texts


def plan_view(plan: Mapping[str, Any], sample: int | None = None,
              at: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The compact answer of ``/api/plan-view`` from the answer of ``/api/plan``.

    Parameters
    ----------
    plan : mapping
        ``pamleg plan --json``'s object (JSON-ready: lists, floats, None).
    sample : int, optional
        The sample shown, or None.
    at : mapping, optional
        ``{"ellipse_to_joint": ..., "stiffness": ...}`` at `sample` (the two
        endpoints' answers), or None.

    Returns
    -------
    dict
        ``samples``, ``t`` (s), ``posture`` {knee, hip} (rad), ``pressures``
        {muscle: Pa or null}, ``feasible``, ``reason``, ``runs``, ``realised``
        {a, b (m), theta_e (rad), null where none}, ``error``, ``K_q_realised``
        (four arrays: K11, K12, K21, K22, N m/rad), ``sample``, ``at``.
    """
    K = plan["K_q_realised"]                                         # (n, 2, 2)
    n, names = len(plan["t"]), list(plan["pressures"])
    arrays = [plan["t"], plan["posture"]["knee"], plan["posture"]["hip"],
              *(plan["pressures"][m] for m in names),
              *(plan["realised"][k] for k in ("a", "b", "theta_e")), plan["error"],
              *([k[r][c] for k in K] for r in (0, 1) for c in (0, 1))]
    flat = rounded([v for a in arrays for v in a])                   # one call: one set-up
    t, knee, hip, *rest = (flat[i * n:(i + 1) * n] for i in range(len(arrays)))
    p, (ra, rb, rth, error), Kr = rest[:len(names)], rest[len(names):len(names) + 4], rest[-4:]
    per_sample, runs = reason_texts(plan)
    return {
        "samples": n, "t": t, "posture": {"knee": knee, "hip": hip},
        "pressures": dict(zip(names, p, strict=True)),
        "feasible": list(plan["feasible"]), "reason": per_sample, "runs": runs,
        "realised": {"a": ra, "b": rb, "theta_e": rth}, "error": error,
        "K_q_realised": Kr, "sample": sample, "at": None if at is None else dict(at),
    }


def sample_posture_deg(plan: Mapping[str, Any], sample: int) -> tuple[str, str]:
    """The plan's posture at `sample` as ``--knee-deg``, ``--hip-deg`` values (deg).

    Parameters
    ----------
    plan : mapping
        ``pamleg plan --json``'s object.
    sample : int

    Returns
    -------
    tuple of str
        ``repr`` of the angles in degrees (the posture flags' unit).
    """
    return tuple(repr(math.degrees(plan["posture"][j][sample]))  # type: ignore[return-value]
                 for j in ("knee", "hip"))
