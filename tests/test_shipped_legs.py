"""The shipped legs: every one loads, the bi-articular leg has the muscle its name
promises, its calibration check passes, and ``pamleg leg NAME`` prints the file."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pamleg
from pamleg.geometry.paths import muscle_paths
from pamleg.leg import SHIPPED_LEGS, shipped_leg, shipped_leg_text
from pamleg.takeoff import plan_takeoff

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize("name", list(SHIPPED_LEGS))
def test_shipped_leg_loads(name: str) -> None:
    leg = shipped_leg(name)
    assert isinstance(leg, pamleg.Leg)
    assert leg.muscles
    assert shipped_leg(name) is leg  # cached, immutable


@pytest.mark.parametrize("name", ["biarticular"])
def test_shared_tables_are_the_reference_legs(name: str) -> None:
    ref, leg = shipped_leg("reference"), shipped_leg(name)
    for table in ("segments", "limits", "takeoff", "body", "study"):
        assert getattr(leg, table) == getattr(ref, table), table
    assert leg.landing.knee == ref.landing.knee
    assert leg.landing.hip == ref.landing.hip
    assert set(leg.landing.pressures) == set(leg.muscle_names)


def test_biarticular_leg_has_a_muscle_spanning_both_joints() -> None:
    leg = shipped_leg("biarticular")
    bi = [m for m in leg.muscles if m.biarticular]
    assert len(bi) == 1
    assert bi[0].joints == ("knee", "hip")
    assert {m.origin.body for m in bi} == {"trunk"} and {m.insertion.body for m in bi} == {"shank"}
    # K12 > 0 needs its two moment arms to agree in sign over the take-off
    tp = plan_takeoff(leg)
    g = muscle_paths(leg, tp.knee, tp.hip).moment_arm[:, leg.muscle_names.index(bi[0].name)]
    assert np.all(np.sign(g[:, 0]) == np.sign(g[:, 1]))
    assert np.all(np.abs(g) > 1e-3)


@pytest.mark.parametrize("script", ["calibrate_biarticular_leg.py"])
def test_calibration_check_passes(script: str) -> None:
    proc = subprocess.run([sys.executable, str(EXAMPLES / script), "--check"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "realisable exactly" in proc.stdout
    assert "MISS" not in proc.stdout


@pytest.mark.parametrize("name", ["biarticular"])
def test_pamleg_leg_prints_the_file(run_pamleg, name: str) -> None:
    proc = run_pamleg("leg", name)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == shipped_leg_text(name)
    assert "[[muscle]]" in proc.stdout and "[calibrated]" in proc.stdout


def test_pamleg_leg_list_names_the_shipped_legs(run_pamleg) -> None:
    proc = run_pamleg("leg", "--list")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == list(SHIPPED_LEGS)


def test_every_listed_leg_ships_its_file() -> None:
    # regression: the list named a leg whose file was not shipped (a traceback on
    # `pamleg leg NAME`); now the list is what the package holds
    for name in SHIPPED_LEGS:
        assert shipped_leg_text(name).strip()

