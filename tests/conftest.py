"""Shared fixtures: a fixed numeric leg, a tiny TOML writer and CLI runners.

Numeric tests use :data:`FIXTURE_LEG`, built from explicit values here, never
the shipped reference leg, whose numbers are recalibrated from time to time.
The reference leg is used only by smoke and CLI tests that compare the CLI
with the API on the same leg.
"""

from __future__ import annotations

import copy
import json
import math
import re
import subprocess
import sys
import tomllib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import pytest

import pamleg

#: The measured DMSP-10-250 force map shipped in the package (Martens & Boblan 2017).
DMSP10_MAP = Path(pamleg.__file__).parent / "data" / "festo-dmsp-10-250-force-map.csv"

#: A design spec that runs in a second: two attachment coordinates of the reference leg,
#: the held ellipse, two static objectives.
SMALL_DESIGN_SPEC = '''base = "reference"
[vary]
"knee.t2" = [0.035, 0.05]
"hip.t4" = [0.06, 0.075]
[plan]
a = 0.15
b = 0.09
theta_e_deg = 90
[objectives]
peak_pressure = "min"
error_mean = "min"
'''

#: A physically sensible dog-sized leg.  Both rest lengths are chosen so that
#: every muscle state is ``ok`` over the whole joint range: the knee PAM spans
#: 0.167-0.220 m (contraction -0.2 % to 24 %, inside max_contraction = 25 %),
#: the hip PAM 0.141-0.180 m (contraction 2.7 % to 23.6 %).
FIXTURE_LEG: dict[str, dict[str, Any]] = {
    "segments": {"l1": 0.22, "l2": 0.25, "l3": 0.05},
    "limits": {"knee_deg": [-120.0, -35.0], "hip_deg": [0.0, 55.0]},
    "pam": {"d0": 0.01, "alpha0_deg": 30.0, "p_max": 6e5, "max_contraction": 0.25},
    "knee": {"t1": 0.02, "r2": 0.2, "t2": 0.04, "l0": 0.22, "k": 3.45,
             "spring_rest_deg": -35.0},
    "hip": {"h1": 0.02, "h2": 0.22, "t4": 0.08, "l0": 0.185, "k": 14.6},
}

# --------------------------------------------------------------------- TOML writer

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.match(key) else json.dumps(key)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # ASCII-escaped; a subset of TOML basic strings
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")


def _is_table_array(value: Any) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, Mapping) for v in value)


def _toml_table(data: Mapping[str, Any], prefix: str, out: list[str]) -> None:
    for key, value in data.items():
        if not isinstance(value, Mapping) and not _is_table_array(value):
            out.append(f"{_toml_key(key)} = {_toml_value(value)}")
    for key, value in data.items():
        name = f"{prefix}.{_toml_key(key)}" if prefix else _toml_key(key)
        if isinstance(value, Mapping):
            out.extend(["", f"[{name}]"])
            _toml_table(value, name, out)
        elif _is_table_array(value):
            for item in value:
                out.extend(["", f"[[{name}]]"])
                _toml_table(item, name, out)


def toml_dumps(data: Mapping[str, Any]) -> str:
    """Write a mapping of tables as TOML (enough for leg files, NaN and inf included)."""
    out: list[str] = []
    _toml_table(data, "", out)
    return "\n".join(out).lstrip("\n") + "\n"


# --------------------------------------------------------------------- fixtures


@pytest.fixture(scope="session")
def leg() -> pamleg.Leg:
    """The fixture leg as a validated :class:`pamleg.Leg`."""
    return pamleg.leg_from_dict(FIXTURE_LEG, source="<fixture leg>")


@pytest.fixture(scope="session")
def hops_leg() -> pamleg.Leg:
    """The antagonistic leg with short windows between hops (return 0.3 s, rest 0.1 s):
    for tests of the hops themselves, not of the waiting."""
    data = tomllib.loads(pamleg.shipped_leg_text("antagonistic"))
    data["sim"].update({"return_time": 0.3, "hop_rest": 0.1})
    return pamleg.leg_from_dict(data, source="<antagonistic, short hops>")


@pytest.fixture
def leg_dict() -> dict[str, dict[str, Any]]:
    """A fresh, editable copy of :data:`FIXTURE_LEG`."""
    return copy.deepcopy(FIXTURE_LEG)


@pytest.fixture
def reference_leg_dict() -> dict[str, Any]:
    """The shipped reference leg file parsed with tomllib (a fresh copy)."""
    return tomllib.loads(pamleg.reference_leg_text())


@pytest.fixture
def dump_toml() -> Callable[[Mapping[str, Any]], str]:
    """The TOML writer of this conftest."""
    return toml_dumps


@pytest.fixture
def write_leg(tmp_path: Path) -> Callable[..., Path]:
    """``write_leg(data, name='leg.toml')`` writes `data` as TOML in tmp_path."""

    def write(data: Mapping[str, Any] | str, name: str = "leg.toml") -> Path:
        path = tmp_path / name
        path.write_text(data if isinstance(data, str) else toml_dumps(data), encoding="utf-8")
        return path

    return write


#: Subprocess timeouts, s: hang detectors, at least 5 times what a command takes on a
#: loaded 2-core machine (a command starts in 5-8 s there, ``reproduce`` takes ~60 s).
COMMAND_TIMEOUT = 300
REPRODUCE_TIMEOUT = 600


def _pamleg_command() -> list[str]:
    script = Path(sys.executable).with_name("pamleg")
    if script.exists():
        return [str(script)]
    return [sys.executable, "-m", "pamleg.cli"]  # pragma: no cover - no installed script


@pytest.fixture(scope="session")
def run_pamleg() -> Callable[..., subprocess.CompletedProcess]:
    """Run the installed ``pamleg`` command as a subprocess.

    The timeout is a hang detector, not a speed test: :data:`COMMAND_TIMEOUT`
    (a whole ``reproduce``, about 60 s on a loaded 2-core machine, gets 600 s).
    """
    cmd = _pamleg_command()

    def run(*args: str | Path) -> subprocess.CompletedProcess:
        timeout = REPRODUCE_TIMEOUT if args and str(args[0]) == "reproduce" else COMMAND_TIMEOUT
        return subprocess.run(cmd + [str(a) for a in args], capture_output=True, text=True,
                              timeout=timeout, check=False)

    return run


class InProcess:
    """Result of ``pamleg.cli.main`` run in-process: ``returncode``, ``stdout``, ``stderr``."""

    def __init__(self, returncode: int, stdout: str, stderr: str):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


@pytest.fixture
def run_main(capsys: pytest.CaptureFixture[str]) -> Callable[..., InProcess]:
    """Run ``pamleg.cli.main([...])`` in-process and capture its output."""
    from pamleg.cli import main

    def run(*args: str | Path) -> InProcess:
        capsys.readouterr()
        code = main([str(a) for a in args])
        out, err = capsys.readouterr()
        return InProcess(code, out, err)

    return run
