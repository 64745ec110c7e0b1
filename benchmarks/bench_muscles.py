"""Muscle sets: full K_q of any muscle set, and pressure planning, one core.

1. ``leg_stiffness`` on 10^7 postures x 3 muscles (the compiled kernel),
   beside ``ellipse_to_joint`` on the same 10^7 postures in the same run:
   target within 3x; again with one pressure row broadcast over the postures.
2. Planning 10^6 samples (``pamleg.planning.solve_pressures``: the affine
   terms, the weighted system, the bounded solve, the realised K_q, ellipse,
   errors and diagnosis), each sample with its own posture and target:
   postures drawn along each leg's take-off; (a) 3 muscles, stiffness only
   (square 3x3), targets the muscles can realise: target <= 0.5 s; (b) 5
   muscles with torque (square 5x5), targets
   from pressures up to 10 % outside the box, so that bounds are active on
   a good share of samples: target <= 5 s; beside
   ``scipy.optimize.lsq_linear(method='bvls')`` per sample, timed on 2000
   samples and extrapolated, with the speed-up.

Prints numbers; never fails on time (exit 1 only if the peer finds a smaller
residual).  ``--n`` scales the sample counts down for a quick look.
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[var] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.optimize import lsq_linear  # noqa: E402

import pamleg  # noqa: E402
from pamleg.core.linalg2 import inv2  # noqa: E402
from pamleg.geometry.kinematics import jacobian  # noqa: E402
from pamleg.motion.takeoff import plan_takeoff  # noqa: E402
from pamleg.planning import solve_pressures  # noqa: E402
from pamleg.planning.pressure_system import foot_rows  # noqa: E402
from pamleg.stiffness import affine_terms, leg_stiffness, muscle_states  # noqa: E402
from pamleg.stiffness.ellipse import (  # noqa: E402
    ellipse_from_axes,
    ellipse_from_stiffness,
    foot_stiffness_from_joint,
)

HERE = Path(__file__).resolve().parent
REPEATS = 3


def _leg(name: str, fallback: Path) -> pamleg.Leg:
    try:
        return pamleg.io.legfile.shipped_leg(name)
    except Exception:  # noqa: BLE001 - the shipped leg may not exist in older trees
        return pamleg.load_leg(fallback)


def _postures(leg: pamleg.Leg, n: int, rng: np.random.Generator):
    (k0, k1), (h0, h1) = leg.limits.knee, leg.limits.hip
    return rng.uniform(k0, k1, n), rng.uniform(h0, h1, n)


def _best(func, repeats: int = REPEATS) -> tuple[float, float]:
    wall = cpu = np.inf
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        func()
        wall, cpu = min(wall, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
    return wall, cpu


def bench_stiffness(n: int) -> None:
    leg = _leg("biarticular", HERE.parent / "tests/data/legs/biarticular_draft.toml")
    rng = np.random.default_rng(0)
    knee, hip = _postures(leg, n, rng)
    p = rng.uniform(0.0, 6e5, (n, len(leg.muscles)))
    leg_stiffness(leg, knee[:10000], hip[:10000], p[:10000])  # compile / load the cache
    pamleg.ellipse_to_joint(leg, 0.15, 0.09, np.pi / 2, knee[:10000], hip[:10000])
    ws, cs = _best(lambda: leg_stiffness(leg, knee, hip, p))
    we, ce = _best(lambda: pamleg.ellipse_to_joint(leg, 0.15, 0.09, np.pi / 2, knee, hip))
    print(f"leg_stiffness, {n:.0e} postures x {len(leg.muscles)} muscles: {ws:.3f} s wall, "
          f"{cs:.3f} s CPU ({ws / n * 1e9:.1f} ns/posture)")
    print(f"ellipse_to_joint, {n:.0e} postures:              {we:.3f} s wall, {ce:.3f} s CPU")
    print(f"  ratio leg_stiffness / ellipse_to_joint: {cs / ce:.2f} (CPU), {ws / we:.2f} "
          "(wall); target <= 3")
    row = p[0]  # one pressure row for every posture (broadcast, as a caller passes it)
    wr, cr = _best(lambda: leg_stiffness(leg, knee, hip, row))
    we2, ce2 = _best(lambda: pamleg.ellipse_to_joint(leg, 0.15, 0.09, np.pi / 2, knee, hip))
    print(f"leg_stiffness, one pressure row broadcast over {n:.0e} postures: {wr:.3f} s wall, "
          f"{cr:.3f} s CPU; ratio to ellipse_to_joint (timed again) {cr / ce2:.2f} (CPU), "
          f"{wr / we2:.2f} (wall); target <= 3")


def _targets(leg, n, rng, spread, torque):
    """n samples whose requested foot stiffness is positive definite (an ellipse)."""
    parts, have = [], 0
    for _ in range(50):
        knee, hip, p = _draw(leg, 2 * n, rng, spread)
        terms = affine_terms(leg, knee, hip)
        K = terms.K0 + (p[..., None, None] * terms.C).sum(axis=-3)
        keep = (K[:, 0, 0] > 0) & (K[:, 0, 0] * K[:, 1, 1] > K[:, 0, 1] ** 2)
        parts.append((knee[keep], hip[keep], p[keep]))
        have += int(keep.sum())
        if have >= n:
            break
    else:
        raise RuntimeError("too few positive definite targets")
    knee, hip, p = (np.concatenate(v)[:n] for v in zip(*parts, strict=True))
    return _finish(leg, knee, hip, p, torque)


def _draw(leg, n, rng, spread):
    # postures along the leg's take-off (where its muscles are designed to work)
    tk = plan_takeoff(leg if leg.takeoff is not None else pamleg.reference_leg())
    t = rng.uniform(0.0, float(tk.t[-1]), n)
    knee, hip = np.interp(t, tk.t, tk.knee), np.interp(t, tk.t, tk.hip)
    p_max = np.array([m.p_max for m in leg.muscles])
    return knee, hip, rng.uniform(-spread, 1.0 + spread, (n, len(leg.muscles))) * p_max


def _finish(leg, knee, hip, p, torque):
    # outside the box the target continues the affine law (what the muscles cannot give)
    terms = affine_terms(leg, knee, hip)
    K = terms.K0 + (p[..., None, None] * terms.C).sum(axis=-3)
    tau = (terms.tau0 + (p[..., None] * terms.T).sum(axis=-2)) if torque else None
    J = jacobian(leg.segments, knee, hip)
    # the planner's input is an ellipse per sample: its axes, as a schedule gives them
    e = ellipse_from_stiffness(foot_stiffness_from_joint(J, K))
    return knee, hip, J, K, tau, ellipse_from_axes(e.a, e.b, e.theta_e)


def _scipy(leg, knee, hip, J, K, tau, m: int) -> tuple[float, np.ndarray]:
    """lsq_linear per sample on the same weighted system; seconds, residuals."""
    terms = affine_terms(leg, knee[:m], hip[:m])
    Jinv = inv2(J[:m])
    A = np.swapaxes(foot_rows(Jinv[..., None, :, :], terms.C), -1, -2)
    b = foot_rows(Jinv, K[:m] - terms.K0)
    if tau is not None:
        JinvT = np.swapaxes(Jinv, -1, -2)
        A = np.concatenate([A, np.einsum("...ij,...mj->...im", JinvT, terms.T)], -2)
        b = np.concatenate([b, np.einsum("...ij,...j->...i", JinvT, tau[:m] - terms.tau0)], -1)
    # the planner holds a muscle that is not 'ok' at a posture at 0 Pa: the same bounds
    held = muscle_states(leg.muscles, terms.length, np.zeros_like(terms.length)) != 0
    upper = np.where(held, 0.0, terms.p_max)
    res = np.empty(m)
    t0 = time.perf_counter()
    for i in range(m):
        r = lsq_linear(A[i], b[i], bounds=(0.0, upper[i] + 1e-300 * held[i]), method="bvls")
        res[i] = np.linalg.norm(A[i] @ r.x - b[i])
    return time.perf_counter() - t0, res, np.linalg.norm(b, axis=-1)


def bench_plan(n: int, label: str, leg: pamleg.Leg, spread: float, torque: bool,
               target: float) -> bool:
    rng = np.random.default_rng(1)
    knee, hip, J, K, tau, requested = _targets(leg, n, rng, spread, torque)
    solve_pressures(leg, knee[:5000], hip[:5000], J[:5000], K[:5000],
                    torque_needed=None if tau is None else tau[:5000])
    plans = []
    wall, cpu = _best(lambda: plans.append(solve_pressures(
        leg, knee, hip, J, K, torque_needed=tau, requested=requested)))
    plan = plans[-1]
    m = 2000
    t_sp, res_sp, bnorm = _scipy(leg, knee, hip, J, K, tau, m)
    worse = float(np.max((plan.residual[:m] - res_sp) / bnorm))  # relative to |b|
    active = np.mean(np.any(plan.active != 0, axis=-1))
    print(f"plan, {label}: {n:.0e} samples, {len(leg.muscles)} muscles"
          f"{', with torque' if torque else ''}: {wall:.3f} s wall, {cpu:.3f} s CPU; "
          f"target <= {target:g} s")
    print(f"  realised exactly: {plan.exact.mean():.1%}; bounds active at {active:.1%}")
    print(f"  scipy lsq_linear(bvls) per sample: {t_sp / m * 1e6:.0f} us/sample -> "
          f"{t_sp / m * n:.1f} s for {n:.0e}; speed-up {t_sp / m * n / cpu:.0f}x; "
          f"largest residual excess over scipy {worse:.1e} (of |b|)")
    return worse <= 1e-8


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=float, default=1.0, help="scale of the sample counts")
    ap.add_argument("--stiffness-only", action="store_true", help="case 1 only")
    args = ap.parse_args(argv)
    bench_stiffness(int(1e7 * args.n))
    if args.stiffness_only:
        return 0
    ok = bench_plan(int(1e6 * args.n), "(a) square, stiffness only",
                    _leg("biarticular", HERE.parent / "tests/data/legs/biarticular_draft.toml"),
                    0.0, False, 0.5)
    ok &= bench_plan(int(1e6 * args.n), "(b) bounded, stiffness and torque",
                     _leg("antagonistic", HERE / "legs/five_muscles.toml"), 0.1, True, 5.0)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
