"""The reproduction report (pamleg.report): artifacts, claims, figures, HTML, writing.

The report is built once per module at a lower resolution (the numbers it
checks do not depend on it); the full-resolution run is the CLI test's.
"""

from __future__ import annotations

import io
import math
import re
import sys

import numpy as np
import pytest

import pamleg
from pamleg.errors import LegError
from pamleg.io.artifacts import Claim, FigureArtifact
from pamleg.io.output import MANIFEST
from pamleg.report import OutputError, check_output_dir, claims_text, reproduce
from pamleg.report import claims as claims_mod
from pamleg.report import figures as figures_mod
from pamleg.report import writer as writer_mod
from pamleg.report.style import COLORS
from pamleg.report.writer import csv_bytes, render_artifact
from pamleg.studies import report_numbers as compute_mod

LOW = {"n_values": 31, "n_grid": 301}
TINY = {"n_values": 11, "n_grid": 101}
FIGURES = ("fig02_centroid_path", "fig03_joint_angles", "fig06_stiffness_pressure",
           "fig08_knee_sweeps", "fig09_hip_sweeps", "fig10_ratio_sweeps",
           "fig11_landing_postures", "fig12_landing_ellipses", "fig13_coupling",
           "fig14_landing_realised")


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    return reproduce(pamleg.reference_leg(), out, **LOW)


@pytest.fixture(scope="module")
def computation():
    return compute_mod.compute(pamleg.reference_leg(), **LOW)


@pytest.fixture(scope="module")
def artifacts(computation):
    return figures_mod.figures(computation)


# --------------------------------------------------------------------------- files


@pytest.mark.slow
def test_every_artifact_is_written_and_non_empty(built):
    names = {p.name for p in built.out.iterdir()}
    for stem in FIGURES:
        for ext in ("png", "svg", "csv"):
            assert f"{stem}.{ext}" in names
    assert {"table1.csv", "report.html", "claims.csv"} <= names
    for p in built.out.iterdir():
        assert p.stat().st_size > 0, p
    assert set(built.files) == set(built.out.iterdir()) - {built.out / MANIFEST}


@pytest.mark.slow
def test_file_formats(built):
    out = built.out
    for stem in FIGURES:
        assert (out / f"{stem}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        svg = (out / f"{stem}.svg").read_text("utf-8")
        assert svg.startswith("<?xml") and "<svg" in svg
        lines = (out / f"{stem}.csv").read_text("utf-8").splitlines()
        assert len(lines) >= 2 and "(" in lines[0]  # header carries units


@pytest.mark.slow
def test_table1_csv(built):
    lines = (built.out / "table1.csv").read_text("utf-8").splitlines()
    header = lines[0]
    assert "Eq. (20) semi-axis (m)" in header and "principal stiffness" in header
    assert len(lines) == 1 + built.computation.landing.n


@pytest.mark.slow
def test_no_temporary_files_left(built):
    assert [p.name for p in built.out.iterdir() if p.name.startswith(".")] == [MANIFEST]
    assert not [p for p in built.out.parent.iterdir() if ".pamleg-" in p.name]


@pytest.mark.slow
def test_files_are_not_private(built):
    """The staging folder comes from mkdtemp (0700); the files get the usual umask mode."""
    import os

    mask = os.umask(0)
    os.umask(mask)
    for p in built.files:
        assert p.stat().st_mode & 0o777 == 0o666 & ~mask


# --------------------------------------------------------------------------- html


def _cells(html: str) -> str:
    """The page without the cells' data-label attributes (their column's heading)."""
    return re.sub(r' data-label="[^"]*"', "", html)


@pytest.mark.slow
def test_report_is_self_contained(built):
    html = (built.out / "report.html").read_text("utf-8")
    assert html.startswith("<!DOCTYPE html>")
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:|//)""", html, re.I)
    assert "http" not in html
    assert not re.search(r"<script", html, re.I)
    assert not re.search(r"<link", html, re.I)
    srcs = re.findall(r'<img[^>]*\ssrc="([^"]*)"', html)
    pngs = [p for p in built.files if p.suffix == ".png"]  # ours and the planner's, if any
    assert len(srcs) == len(pngs) >= len(FIGURES)
    assert all(s.startswith("data:image/png;base64,") for s in srcs)


@pytest.mark.slow
def test_report_has_claims_intervals_table1_and_findings(built):
    html = (built.out / "report.html").read_text("utf-8")
    for heading in ("The paper's claims", "Feasible intervals of Section 5.2", "Table 1",
                    "Findings beyond the paper", "Requested vs realised"):
        assert heading in html
    for cl in built.claims:
        assert cl.computed.replace("&", "&amp;").replace("<", "&lt;")[:40] in html or \
            cl.computed[:20] in html
    for stem in FIGURES:
        assert f'id="{stem}"' in html


@pytest.mark.slow
def test_claims_table_shows_each_verdict_and_the_legend(built):
    """By construction, existence only and the rest are shown as such, not as agreement."""
    import csv

    html = _cells((built.out / "report.html").read_text("utf-8"))
    counts = claims_text.verdict_counts(built.claims)
    assert f"claims: {claims_text.summary(counts)}." in html
    assert counts["by_construction"] > 0
    assert html.count('<td class="na">consistent by construction</td>') == \
        counts["by_construction"]
    assert html.count('<td class="yes">agree</td>') == counts["agree"]
    assert "docs/claims.md" in html
    for key in {k for c in built.claims for k in c.legend}:
        assert f"<dt>{key}</dt>" in html
    with open(built.out / "claims.csv", encoding="utf-8") as f:
        table = list(csv.DictReader(f))
    assert [r["verdict"] for r in table] == [claims_text.verdict_words(c) for c in built.claims]
    assert [r["how checked"] for r in table] == [claims_text.how_checked(c)
                                                 for c in built.claims]


@pytest.mark.slow
def test_interval_table_says_the_range_is_the_legs(built):
    html = (built.out / "report.html").read_text("utf-8")
    assert "<th>pamleg: within the leg&#x27;s computed paper-form range</th>" in html
    assert "pamleg: paper-form range<" not in html


@pytest.mark.slow
def test_interval_table_columns(built):
    """Regression: the paper-form and exact-form columns were once swapped."""
    from html import escape

    html = _cells((built.out / "report.html").read_text("utf-8"))
    fe = built.computation.studies.feasibility
    cells = [escape(claims_text.format_intervals(fe[("a", cr)], "knee"))
             for cr in ("paper", "exact", "posture")]
    assert "<td>" + "</td><td>".join(cells) + "</td>" in html


# --------------------------------------------------------------------------- claims


@pytest.mark.slow
def test_claims_cover_the_paper(built):
    topics = " ".join(c.topic for c in built.claims)
    for where in ("Section 2", "Section 3", "Conclusion 1", "Section 5.2.1", "Section 5.2.2",
                  "Section 5.2.3", "Conclusion 2", "Section 6", "Conclusion 3"):
        assert where in topics
    assert all(isinstance(c, Claim) and c.agrees in (True, False, None) for c in built.claims)
    assert any(c.verdict == "cannot_check" for c in built.claims)  # Table 1's numbers
    for c in built.claims:
        assert c.paper and c.computed and claims_text.how_checked(c)
        assert "nan" not in c.computed.lower()


def _edited_claims(reference_leg_dict, table, key, factor):
    reference_leg_dict[table][key] *= factor
    leg = pamleg.leg_from_dict(reference_leg_dict, "<edited>")
    return claims_mod.claims(compute_mod.compute(leg, **LOW))


@pytest.mark.parametrize("table,key,factor", [("knee", "k", 1.3), ("hip", "t4", 0.95)])
def test_claims_are_computed_from_the_leg(computation, reference_leg_dict, table, key, factor):
    before = claims_mod.claims(computation)
    after = _edited_claims(reference_leg_dict, table, key, factor)
    assert [c.paper for c in before] == [c.paper for c in after]  # same claims...
    changed = [a.topic for a, b in zip(after, before, strict=True) if a.computed != b.computed]
    assert any("Conclusion 1" in t for t in changed)  # ...computed afresh
    assert len(changed) >= 3


def test_range_claim_verdict_follows_the_numbers(reference_leg_dict):
    cl = _edited_claims(reference_leg_dict, "knee", "k", 1.5)
    knee = next(c for c in cl if "Conclusion 1" in c.topic and c.paper.startswith("knee"))
    assert knee.verdict == "disagree"  # 3.45 * 1.5 is far outside 5 % of the paper's 3.45


# --------------------------------------------------------------------------- figures


def test_figures_have_labelled_axes_and_legends(artifacts):
    assert [a.name for a in artifacts] == list(FIGURES)
    for art in artifacts:
        assert isinstance(art, FigureArtifact) and art.caption and art.title
        axes = art.figure.axes
        assert axes, art.name
        for ax in axes:
            assert ax.get_xlabel().strip(), (art.name, ax.get_title())
            assert ax.get_ylabel().strip(), (art.name, ax.get_title())
            assert re.search(r"\(.+\)", ax.get_xlabel() + ax.get_ylabel()), art.name  # units
        assert art.figure.legends or any(ax.get_legend() for ax in axes), art.name


def test_figure_colours_come_from_the_style(artifacts):
    from matplotlib.colors import to_rgb

    allowed = {to_rgb(c) for c in COLORS.values()}
    for art in artifacts:
        for ax in art.figure.axes:
            for line in ax.get_lines():
                assert to_rgb(line.get_color()) in allowed, (art.name, line.get_label())
            for coll in ax.collections:
                for fc in coll.get_facecolor():
                    assert tuple(fc[:3]) in allowed, (art.name, coll.get_label())


def test_rendering_is_deterministic(artifacts):
    art = artifacts[3]
    first = render_artifact(art)
    assert first == render_artifact(art)
    assert b"<dc:date>" not in first[f"{art.name}.svg"]


def test_ellipse_outline_follows_eq20(computation):
    """Outline points satisfy dX^T K_F dX = 1 with K_F of Eq. (20); a-axis at -theta_e."""
    rng = np.random.default_rng(3)
    a = rng.uniform(0.05, 0.3, 6)
    b = rng.uniform(0.02, 0.2, 6)
    th = rng.uniform(0, np.pi, 6)
    pts = figures_mod.ellipse_outline(a, b, th, np.zeros((6, 2)), n=50)
    K = pamleg.foot_stiffness(a, b, th)
    energy = np.einsum("kni,kij,knj->kn", pts, K, pts)
    np.testing.assert_allclose(energy, 1.0, rtol=1e-12)
    np.testing.assert_allclose(pts[:, 0], np.stack([a * np.cos(th), -a * np.sin(th)], -1),
                               atol=1e-15)


def test_csv_bytes_blank_nan():
    text = csv_bytes(("x (m)", "y, z (N)"), np.array([[1.0, np.nan], [0.5, 2.0]])).decode()
    assert text == 'x (m),"y, z (N)"\n1,\n0.5,2\n'


# --------------------------------------------------------------------------- failures


@pytest.fixture
def quick(monkeypatch):
    """Only two figure builders and no stiffness planner: exercises the writer fast."""
    monkeypatch.setattr(figures_mod, "BUILDERS",
                        ("_fig03_joint_angles_only", "_fig11_landing_postures"))
    monkeypatch.setattr(figures_mod, "_fig03_joint_angles_only",
                        lambda c: figures_mod._fig02_03_takeoff(c)[1:], raising=False)
    _fake_planner(monkeypatch, lambda plans: [])
    monkeypatch.setattr(writer_mod, "_beyond_parts", lambda c: ([], []))
    monkeypatch.setattr(writer_mod, "_dynamics_parts", lambda leg, takeoff: ([], None, "stubbed"))


def test_failure_half_way_leaves_nothing(tmp_path, monkeypatch):
    def boom(c):
        raise RuntimeError("figure builder failed")

    monkeypatch.setattr(figures_mod, "_fig11_landing_postures", boom)
    out = tmp_path / "out"
    with pytest.raises(RuntimeError, match="figure builder failed"):
        reproduce(pamleg.reference_leg(), out, **LOW)
    assert list(tmp_path.iterdir()) == []  # not even an empty folder


# A failure while writing (a full disk): tests/io/test_output.py.


def test_output_folder_under_a_file(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(OutputError, match=r"cannot write to output folder .*file/sub"):
        check_output_dir(f / "sub")
    with pytest.raises(OutputError):
        reproduce(pamleg.reference_leg(), f, **LOW)


@pytest.mark.slow
def test_progress_bar_on_a_stream(tmp_path, quick):
    stream = io.StringIO()
    reproduce(pamleg.reference_leg(), tmp_path, progress=stream, **TINY)
    text = stream.getvalue()
    assert text.startswith("\r[") and text.endswith("\n") and "/" in text


# --------------------------------------------------------------------------- plan report


def _fake_planner(monkeypatch, figures, claims=None):
    """The writer's collaborator report.planner replaced (the writer is under test)."""
    monkeypatch.setattr(writer_mod.planner, "figures", figures)
    monkeypatch.setattr(writer_mod.planner, "claims", claims or (lambda plans: []))


@pytest.mark.slow
def test_plan_report_artifacts_are_included(tmp_path, monkeypatch):
    def figs(leg):
        from matplotlib.figure import Figure

        fig = Figure()
        ax = fig.subplots()
        ax.plot([0, 1], [0, 1], color=COLORS["pressure_knee"], label="p")
        ax.set(xlabel="t (s)", ylabel="p (Pa)")
        return [FigureArtifact("plan_test", "Plan test", "A plan figure.", fig,
                               ("t (s)", "p (Pa)"), np.array([[0.0, 1.0]]))]

    def cls(leg):
        return [Claim("Planner", "plans are feasible", "computed", True, "test")]

    monkeypatch.setattr(figures_mod, "BUILDERS", ("_fig11_landing_postures",))
    _fake_planner(monkeypatch, figs, cls)
    monkeypatch.setattr(writer_mod, "_beyond_parts", lambda c: ([], []))
    monkeypatch.setattr(writer_mod, "_dynamics_parts", lambda leg, takeoff: ([], None, "stubbed"))
    res = reproduce(pamleg.reference_leg(), tmp_path, **TINY)
    assert (tmp_path / "plan_test.png").stat().st_size > 0
    html = (tmp_path / "report.html").read_text("utf-8")
    assert 'id="plan_test"' in html and "Stiffness planning" in html
    assert res.claims[-1].topic == "Planner"


@pytest.mark.slow
def test_plan_report_skipped_when_the_leg_lacks_a_table(tmp_path, monkeypatch):
    def plans(leg, takeoff=None):  # the plans need a table the leg lacks
        raise LegError(leg.source, "body", None, "table is missing (needed here)")

    monkeypatch.setattr(figures_mod, "BUILDERS", ("_fig11_landing_postures",))
    monkeypatch.setattr(writer_mod, "report_plans", plans)
    monkeypatch.setattr(writer_mod, "_beyond_parts", lambda c: ([], []))
    monkeypatch.setattr(writer_mod, "_dynamics_parts", lambda leg, takeoff: ([], None, "stubbed"))
    reproduce(pamleg.reference_leg(), tmp_path, **TINY)
    html = (tmp_path / "report.html").read_text("utf-8")
    assert "stiffness-planning figures were skipped" in html and "[body]" in html


def test_claim_thresholds_are_documented():
    assert 0 < claims_mod.RANGE_TOLERANCE < 1
    assert math.isclose(pamleg.report.paper.PAPER["resolution"]["theta_e"], math.pi / 32)



#: Every figure of the report on coarse grids (two landing angles and two held a for the
#: simulated jumps): the same figures and SVG writer as the full run.
_SEED_SCRIPT = """
import sys
import pamleg
from pamleg.report import writer
from pamleg.studies import jump_evidence as dyn
real = dyn.compute_dynamics
writer.compute_dynamics = lambda leg, takeoff: real(
    leg, theta_e_deg=(60.0, 90.0), scales=(1.0, dyn.CARRY_SCALE), takeoff=takeoff)
writer.reproduce(pamleg.reference_leg(), sys.argv[1], n_values=11, n_grid=101)
"""


@pytest.mark.slow
def test_svg_bytes_do_not_depend_on_the_hash_seed(tmp_path):
    """Regression: the SVG clip ids hashed the layout solver's last digits, which
    changed from run to run (here: with PYTHONHASHSEED 1 vs 3), so two runs of
    `make reproduce` wrote different fig10 SVGs."""
    import os
    import subprocess

    runs = []
    for seed in ("1", "3"):  # the two runs side by side (they share nothing)
        out = tmp_path / f"seed{seed}"
        env = {**os.environ, "PYTHONHASHSEED": seed, "PAMLEG_NO_NUMBA": "1"}
        runs.append((out, subprocess.Popen([sys.executable, "-c", _SEED_SCRIPT, str(out)],
                                           env=env)))
    outs = []
    for out, proc in runs:
        assert proc.wait(timeout=600) == 0
        outs.append({p.name: p.read_bytes() for p in sorted(out.glob("*.svg"))})
    assert outs[0].keys() == outs[1].keys() and len(outs[0]) > 10
    assert [n for n in outs[0] if outs[0][n] != outs[1][n]] == []
