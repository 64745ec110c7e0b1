"""``pamleg fit-pam`` on the command line: text and JSON output, --validate, --out, and every
bad-data case through the real command (exit 2, one line, no traceback)."""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from conftest import DMSP10_MAP
from pamleg.forcelaw.fit import FIT_KEYS, fit_law
from pamleg.io.forcemap import read_force_data

HEADER = "pressure_pa,length_m,force_n"


def _rows() -> list[str]:
    return [ln for ln in DMSP10_MAP.read_text(encoding="utf-8").splitlines()
            if ln and ln[0].isdigit()]


@pytest.fixture(scope="module")
def halves(tmp_path_factory) -> tuple[Path, Path]:
    """The shipped map split by pressure: every other pressure (both ends), and the rest."""
    folder = tmp_path_factory.mktemp("halves")
    rows = _rows()
    P = sorted({float(r.split(",")[0]) for r in rows})
    keep = set(P[0::2])
    fit, held = folder / "fit.csv", folder / "held.csv"
    fit.write_text("\n".join([HEADER] + [r for r in rows if float(r.split(",")[0]) in keep]),
                   encoding="utf-8")
    held.write_text("\n".join([HEADER] + [r for r in rows if float(r.split(",")[0]) not in keep]),
                    encoding="utf-8")
    return fit, held


def _strict(text: str) -> dict:
    def refuse(name: str) -> None:
        raise AssertionError(f"non-finite JSON number {name}")

    return json.loads(text, parse_constant=refuse)


@pytest.mark.parametrize("law", ["chou", "tondu", "sarosi", "map"])
def test_json_contract(run_main, law, halves):
    fit, held = halves
    r = run_main("fit-pam", fit, "--law", law, "--validate", held, "--json")
    assert r.returncode == 0, r.stderr
    out = _strict(r.stdout)
    assert set(out) == {"law", "params", "rest_length", "rms", "max_error_pct", "residuals",
                        "validation"}
    assert out["law"] == law and set(out["params"]) == set(FIT_KEYS[law])
    assert out["rest_length"] == 0.25
    assert len(out["residuals"]) == len(read_force_data(fit))
    assert set(out["validation"]) == {"rms", "max_error_pct", "predicted"}
    heldout = read_force_data(held)
    assert len(out["validation"]["predicted"]) == len(heldout)
    # the numbers are the API's
    api = fit_law(read_force_data(fit), law)
    assert out["rms"] == pytest.approx(api.rms, rel=1e-9, abs=1e-12)
    v = api.validate(heldout)
    assert out["validation"]["max_error_pct"] == pytest.approx(v.max_error_pct, rel=1e-9)
    # max_error_pct is relative to the held-out set's own largest force
    pred = np.array(out["validation"]["predicted"])
    assert out["validation"]["max_error_pct"] == pytest.approx(
        100 * np.abs(pred - heldout.force).max() / heldout.force.max(), rel=1e-9)


def test_without_validate_there_is_no_validation_key(run_main):
    r = run_main("fit-pam", DMSP10_MAP, "--law", "chou", "--json")
    assert r.returncode == 0, r.stderr
    assert "validation" not in _strict(r.stdout)


def test_text_prints_the_errors_and_a_pam_table(run_main):
    r = run_main("fit-pam", DMSP10_MAP, "--law", "sarosi")
    assert r.returncode == 0, r.stderr
    assert "max error" in r.stdout and "rms" in r.stdout
    table = r.stdout[r.stdout.index("[pam]"):]
    pam = tomllib.loads(table)["pam"]
    fit = fit_law(read_force_data(DMSP10_MAP), "sarosi")
    assert pam["law"] == "sarosi"
    for k in "abcdef":
        assert pam[k] == pytest.approx(fit.params[k], rel=1e-9)
    assert not any(w in r.stdout.lower() for w in ("nan", " inf"))


def test_map_says_its_in_sample_error_is_zero_by_construction(run_main):
    r = run_main("fit-pam", DMSP10_MAP, "--law", "map")
    assert r.returncode == 0, r.stderr
    assert "by construction" in r.stdout and 'law = "map"' in r.stdout


def test_d0_flag_holds_the_diameter(run_main):
    r = run_main("fit-pam", DMSP10_MAP, "--law", "tondu", "--d0", "0.01", "--json")
    assert r.returncode == 0, r.stderr
    assert _strict(r.stdout)["params"]["d0"] == 0.01


def test_out_writes_the_figure(run_main, tmp_path, halves):
    fit, held = halves
    out = tmp_path / "fig"
    r = run_main("fit-pam", fit, "--law", "sarosi", "--validate", held, "--out", out)
    assert r.returncode == 0, r.stderr
    for ext in ("png", "svg", "csv"):
        f = out / f"fit_pam.{ext}"
        assert f.is_file() and f.stat().st_size > 0, ext
    assert (out / "fit_pam.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = np.genfromtxt(out / "fit_pam.csv", delimiter=",", skip_header=1)
    n_fit, n_held = len(read_force_data(fit)), len(read_force_data(held))
    assert rows.shape == (n_fit + n_held, 7)
    assert rows[:, 6].sum() == n_held  # the held-out flag column
    np.testing.assert_allclose(rows[:, 5], rows[:, 4] - rows[:, 3], atol=1e-6)


# ------------------------------------------------------------------ bad input


def _one_line(proc, *needles: str) -> None:
    lines = proc.stderr.splitlines()
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert len(lines) == 1 and lines[0].startswith("pamleg: error:"), proc.stderr
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


GOOD = ["50000,0.25,0.0", "300000,0.25,230.0", "300000,0.22,40.0", "600000,0.25,500.0",
        "600000,0.22,150.0", "600000,0.20,30.0"]

BAD_DATA = {
    "missing column": ("pressure_pa,length_m\n300000,0.25\n", "chou", "missing column 'force_n'"),
    "NaN": (HEADER + "\n300000,nan,200\n", "chou", "must be finite"),
    "negative pressure": (HEADER + "\n-300000,0.25,200\n", "chou", "negative pressure"),
    "negative force": (HEADER + "\n300000,0.25,-200\n", "chou", "a muscle cannot push"),
    "fewer points than parameters": (HEADER + "\n" + "\n".join(GOOD[3:5]) + "\n", "tondu",
                                     "2 data rows for the 3 parameters"),
    "a single pressure": (HEADER + "\n" + "\n".join(GOOD[3:]) + "\n", "chou",
                          "a single pressure"),
    "non-grid data for map": (HEADER + "\n" + "\n".join(GOOD) + "\n", "map", "not a full grid"),
    "all forces zero": (HEADER + "\n300000,0.25,0\n600000,0.22,0\n600000,0.25,0\n", "chou",
                        "every measured force is 0"),
    "empty file": ("", "chou", "empty file"),
    "only a header": (HEADER + "\n# nothing measured\n", "chou", "no data rows"),
}


@pytest.mark.parametrize("case", list(BAD_DATA))
def test_bad_data_through_the_real_command(run_pamleg, tmp_path, case):
    text, law, needle = BAD_DATA[case]
    path = tmp_path / "data.csv"
    path.write_text(text, encoding="utf-8")
    _one_line(run_pamleg("fit-pam", path, "--law", law), str(path), needle)


def test_not_a_file_and_no_file(run_pamleg, tmp_path):
    _one_line(run_pamleg("fit-pam", tmp_path, "--law", "chou"), "not a regular file")
    _one_line(run_pamleg("fit-pam", tmp_path / "none.csv", "--law", "chou"), "no such file")


def test_bad_validate_file(run_pamleg, tmp_path):
    bad = tmp_path / "held.csv"
    bad.write_text(HEADER + "\n300000,0.25,0\n", encoding="utf-8")
    _one_line(run_pamleg("fit-pam", DMSP10_MAP, "--law", "chou", "--validate", bad),
              "every measured force is 0")


@pytest.mark.parametrize(("flags", "needle"), [
    (["--law", "martens"], "invalid choice"),
    ([], "--law"),
    (["--law", "chou", "--rest-length", "0"], "--rest-length"),
    (["--law", "chou", "--rest-length", "nan"], "must be finite"),
    (["--law", "chou", "--rest-length", "0.2"], "over-stretched"),
    (["--law", "chou", "--d0", "5"], "--d0"),
    (["--law", "sarosi", "--d0", "0.01"], "has no d0"),
    (["--law", "map", "--d0", "0.01"], "has no d0"),
])
def test_bad_flags(run_main, flags, needle):
    r = run_main("fit-pam", DMSP10_MAP, *flags)
    _one_line(r, needle)


def test_a_failed_run_writes_no_folder(run_main, tmp_path):
    out = tmp_path / "fig"
    r = run_main("fit-pam", DMSP10_MAP, "--law", "sarosi", "--d0", "0.01", "--out", out)
    assert r.returncode == 2 and not out.exists()
    bad = tmp_path / "bad.csv"
    bad.write_text(HEADER + "\n", encoding="utf-8")
    r = run_main("fit-pam", bad, "--law", "chou", "--out", out)
    assert r.returncode == 2 and not out.exists()


def test_shipped_map_numbers_are_finite(run_main):
    r = run_main("fit-pam", DMSP10_MAP, "--law", "tondu", "--json")
    out = _strict(r.stdout)
    assert all(math.isfinite(v) for v in out["params"].values())


def test_docs_list_the_flag_ranges():
    from pamleg.model.ranges import DIAMETER, LENGTH

    doc = (Path(__file__).resolve().parents[1] / "docs/cli.md").read_text(encoding="utf-8")
    for name, r, flag in (("LENGTH", LENGTH, "--rest-length"), ("DIAMETER", DIAMETER, "--d0")):
        row = next(line for line in doc.splitlines() if line.startswith(f"| `{name}`"))
        assert r.text() in row and flag in row, row
    assert "## fit-pam" in doc
