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
from pamleg.io.forcemap_file import read_force_data
from pamleg.studies.force_fit import FIT_KEYS, fit_law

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

    doc = (Path(__file__).resolve().parents[2] / "docs/cli.md").read_text(encoding="utf-8")
    for name, r, flag in (("LENGTH", LENGTH, "--rest-length"), ("DIAMETER", DIAMETER, "--d0")):
        row = next(line for line in doc.splitlines() if line.startswith(f"| `{name}`"))
        assert r.text() in row and flag in row, row
    assert "## fit-pam" in doc


# ------------------------------------------------------- values below the resolution


def _grid_csv(path: Path, rows: list[tuple[float, float, float]]) -> Path:
    path.write_text(HEADER + "\n" + "\n".join(f"{p!r},{l!r},{f!r}" for p, l, f in rows) + "\n",
                    encoding="utf-8")
    return path


_SLIVERS = {
    # (rows, line, column) of the first refused value
    "pressures near 1e-300": ([(0.0, 0.25, 0.0), (0.0, 0.22, 0.0), (1e-300, 0.25, 1.0),
                               (1e-300, 0.22, 0.5), (2e-300, 0.25, 2.0), (2e-300, 0.22, 1.0)],
                              4, "pressure_pa"),
    "subnormal forces": ([(0.0, 0.25, 0.0), (0.0, 0.22, 0.0), (3e5, 0.25, 5e-320),
                          (3e5, 0.22, 1e-320), (6e5, 0.25, 4e-320), (6e5, 0.22, 2e-320)],
                         4, "force_n"),
    "a pressure of half a pascal": ([(0.5, 0.25, 1.0), (0.5, 0.22, 0.5), (6e5, 0.25, 200.0),
                                     (6e5, 0.22, 100.0)], 2, "pressure_pa"),
    "a force of a tenth of a millinewton": ([(3e5, 0.25, 1e-4), (3e5, 0.22, 0.0),
                                             (6e5, 0.25, 200.0), (6e5, 0.22, 100.0)],
                                            2, "force_n"),
}


@pytest.mark.parametrize("law", ["map", "chou", "sarosi"])
@pytest.mark.parametrize("case", list(_SLIVERS))
def test_values_below_the_resolution_are_one_line_without_warnings(run_pamleg_strict, tmp_path,
                                                                   case, law):
    rows, line, col = _SLIVERS[case]
    path = _grid_csv(tmp_path / "data.csv", rows)
    r = run_pamleg_strict("fit-pam", path, "--law", law)
    _one_line(r, str(path), f"line {line}, {col}", "below the resolution")


@pytest.fixture
def run_pamleg_strict(run_pamleg, monkeypatch):
    """The installed command with every Python warning an error (a warning fails the run)."""
    monkeypatch.setenv("PYTHONWARNINGS", "error")
    return run_pamleg


_DEGENERATE = {
    # near-duplicate grid lines: the map refuses them (the fits may use them)
    "pressures 1 ulp apart": ([(3e5, 0.25, 100.0), (3e5, 0.22, 50.0),
                               (300000.00000000006, 0.25, 101.0),
                               (300000.00000000006, 0.22, 51.0)], "differ by less than"),
    "lengths 1 ulp apart": ([(3e5, 0.25, 100.0), (3e5, 0.22, 50.0), (6e5, 0.25, 200.0),
                             (6e5, 0.22000000000000003, 100.0), (6e5, 0.22, 100.0),
                             (3e5, 0.22000000000000003, 50.0)], "differ by less than"),
    "one pressure, rows repeated": ([(3e5, 0.25, 100.0), (3e5, 0.22, 50.0)] * 2,
                                    "a single pressure"),
    "one row": ([(3e5, 0.25, 100.0)], "a single pressure"),
    "forces of 1e300": ([(3e5, 0.25, 1e300), (3e5, 0.22, 1e300), (6e5, 0.25, 1e300),
                         (6e5, 0.22, 1e300)], "must be within"),
}


@pytest.mark.parametrize("case", list(_DEGENERATE))
def test_degenerate_maps_are_one_line(run_pamleg_strict, tmp_path, case):
    rows, needle = _DEGENERATE[case]
    path = _grid_csv(tmp_path / "data.csv", rows)
    _one_line(run_pamleg_strict("fit-pam", path, "--law", "map"), str(path), needle)


@pytest.mark.slow
def test_negative_zero_is_zero_and_extreme_valid_values_fit(run_pamleg_strict, tmp_path):
    """-0 reads as 0; values at the resolution and at the range's top fit without a warning."""
    negzero = _grid_csv(tmp_path / "negzero.csv", [
        (-0.0, 0.25, -0.0), (-0.0, 0.22, 0.0), (3e5, 0.25, 100.0), (3e5, 0.22, 50.0),
        (6e5, 0.25, 200.0), (6e5, 0.22, 100.0)])
    data = read_force_data(negzero)
    assert not np.signbit(data.pressure).any() and not np.signbit(data.force).any()
    extreme = _grid_csv(tmp_path / "extreme.csv", [
        (0.0, 0.25, 0.0), (0.0, 0.2, 0.0), (1.0, 0.25, 1e-3), (1.0, 0.2, 0.0),
        (1e8, 0.25, 1e7), (1e8, 0.2, 1e-3)])
    all_equal = _grid_csv(tmp_path / "equal.csv", [
        (3e5, 0.25, 100.0), (3e5, 0.22, 100.0), (6e5, 0.25, 100.0), (6e5, 0.22, 100.0)])
    for path in (negzero, extreme, all_equal):
        for law in ("map", "chou", "tondu"):
            r = run_pamleg_strict("fit-pam", path, "--law", law, "--json")
            assert r.returncode == 0 and r.stderr == "", (path.name, law, r.stderr)
            out = _strict(r.stdout)
            assert all(math.isfinite(v) for v in out["params"].values())
            assert math.isfinite(out["rms"]) and math.isfinite(out["max_error_pct"])


def test_docs_state_the_resolutions():
    from pamleg.io.forcemap_file import FORCE_RESOLUTION, LENGTH_RESOLUTION, PRESSURE_RESOLUTION

    doc = (Path(__file__).resolve().parents[2] / "docs/force-laws.md").read_text(encoding="utf-8")
    text = " ".join(doc.split())
    assert f"0 or at least {PRESSURE_RESOLUTION:g} Pa" in text
    assert f"0 or at least {FORCE_RESOLUTION:g} N" in text
    assert f"{LENGTH_RESOLUTION:g} m" in text


# ---------------------------------------------------------------- the printed table


@pytest.mark.parametrize("law", ["sarosi", "map"])
def test_printed_table_pastes_into_a_leg_and_keeps_its_p_max(run_pamleg, tmp_path, law):
    """The [pam] table fit-pam prints replaces a leg's [pam] (keeping its p_max line): the leg
    loads, plan and stiffness run, and p_max is the leg's, not the data's top pressure."""
    import pamleg

    r = run_pamleg("fit-pam", DMSP10_MAP.resolve(), "--law", law)
    assert r.returncode == 0, r.stderr
    table = r.stdout[r.stdout.index("[pam]"):]
    assert "p_max" not in tomllib.loads(table)["pam"]
    top = max(float(row.split(",")[0]) for row in _rows())
    assert f"{top:g}" in table  # the data's range, as a comment
    leg_text = (DMSP10_MAP.parent / "dmsp10_leg.toml").read_text(encoding="utf-8")
    lines = leg_text.splitlines()
    start = lines.index("[pam]")
    end = next(i for i in range(start + 1, len(lines)) if lines[i].startswith("["))
    p_max_line = next(ln for ln in lines[start:end] if ln.startswith("p_max"))
    leg_p_max = tomllib.loads(p_max_line)["p_max"]
    assert leg_p_max < top
    pasted = lines[:start] + table.splitlines() + [p_max_line, ""] + lines[end:]
    leg = tmp_path / "leg.toml"
    leg.write_text("\n".join(pasted) + "\n", encoding="utf-8")
    loaded = pamleg.load_leg(leg)
    assert all(m.law == law and m.p_max == leg_p_max for m in loaded.muscles)
    for argv in (["plan", "--leg", leg, "--a", "0.15", "--b", "0.09", "--theta-e-deg", "90",
                  "--json"],
                 ["stiffness", "--leg", leg, "--knee-deg", "-60", "--hip-deg", "30",
                  "--p-knee-mpa", "0.3", "--p-hip-mpa", "0.3", "--json"]):
        r = run_pamleg(*argv)
        # plan warns of the samples it cannot realise (this leg is not tuned to the map)
        assert r.returncode == 0 and "error" not in r.stderr, (argv[0], r.stderr)
        json.loads(r.stdout)
