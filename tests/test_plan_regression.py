"""``pamleg plan`` on the paper's layout prints what it printed before muscle sets (1e-12).

The files in ``tests/data/regression/`` are the JSON output of the plain,
best and loaded best diagonal plans of the reference leg for the held ellipse
(a 0.15 m, b 0.09 m, theta_e 90 deg), captured before the muscle-set rewrite;
every key they hold must come out the same, the new keys are extra.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import pamleg
from pamleg.planning import plan_takeoff_pressures

DATA = Path(__file__).parent / "data" / "regression"
HELD = ["--a", "0.15", "--b", "0.09", "--theta-e-deg", "90"]


def _same(new, old, path="$"):
    if isinstance(old, dict):
        assert isinstance(new, dict), path
        for key, value in old.items():
            assert key in new, f"{path}.{key} is gone"
            _same(new[key], value, f"{path}.{key}")
    elif isinstance(old, list):
        assert isinstance(new, list) and len(new) == len(old), path
        for i, (a, b) in enumerate(zip(new, old, strict=True)):
            _same(a, b, f"{path}[{i}]")
    elif isinstance(old, float):
        assert new == pytest.approx(old, rel=1e-12, abs=1e-12), path
    else:
        assert new == old, path


@pytest.mark.parametrize(("name", "flags"), [
    ("reference_plan.json", []),
    ("reference_plan_best.json", ["--best-diagonal"]),
    ("reference_plan_best_loaded.json", ["--best-diagonal", "--loaded"]),
])
def test_legacy_plan_json_is_unchanged(run_main, name, flags):
    r = run_main("plan", *HELD, *flags, "--json")
    assert r.returncode == 0
    new = json.loads(r.stdout)
    _same(new, json.loads((DATA / name).read_text()))
    # the keys every leg's plan prints now
    assert set(new["pressures"]) == {"knee", "hip"}
    np.testing.assert_array_equal(np.array(new["K_q_realised"])[:, 0, 1], 0.0)
    assert np.array(new["K_q_target"]).shape == (len(new["t"]), 2, 2)


def test_the_bounded_solve_is_the_best_feasible_diagonal_for_the_papers_layout():
    # the one solve of pamleg.planning, on muscles knee and hip with bounds 0..p_max,
    # is the closed-form best feasible diagonal of pamleg.plan (a special case)
    leg = pamleg.reference_leg()
    general = plan_takeoff_pressures(leg, 0.15, 0.09, math.pi / 2)
    best = pamleg.plan.plan_takeoff_stiffness(leg, 0.15, 0.09, math.pi / 2,
                                              diagonal="best-feasible")
    np.testing.assert_allclose(general.pressure("knee"), best.p_knee, rtol=1e-9, atol=1e-3)
    np.testing.assert_allclose(general.pressure("hip"), best.p_hip, rtol=1e-9, atol=1e-3)
    np.testing.assert_allclose(general.error, best.error, rtol=1e-9)
    # and it says why the exact K_q is out of reach: no muscle couples the joints
    assert set(general.reason_labels) == {"no-coupling"}
