"""The simulated jump's figures mark every hop (pamleg.report.sim_figures)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

from pamleg.report.sim_figures import hop_events, sim_figures  # noqa: E402
from pamleg.sim.jump import simulate_jump  # noqa: E402


@pytest.fixture(scope="module")
def two_hops(hops_leg):
    s = hops_leg.study
    return simulate_jump(hops_leg, s.a, s.b, s.theta_e, controller="impedance", hops=2)


def _dotted_lines(ax) -> list[float]:  # noqa: ANN001
    return sorted(float(line.get_xdata()[0]) for line in ax.get_lines()
                  if line.get_linestyle() == ":")


def test_every_hop_s_lift_off_and_touchdown_are_events(two_hops):
    r = two_hops
    assert r.hop_summary["completed"] == 2
    events = hop_events(r)
    assert [e[2] for e in events] == [1, 2]
    (off1, down1, _), (off2, down2, _) = events
    assert off1 < down1 < off2 < down2  # absolute times, in order
    assert (off1, down1) == (r.achieved["liftoff_time"], r.landing["touchdown_time"])
    assert (off2, down2) == (r.hops[1]["achieved"]["liftoff_time"],
                             r.hops[1]["landing"]["touchdown_time"])


def test_the_time_figures_draw_a_line_at_each_event_and_number_later_hops(two_hops):
    events = hop_events(two_hops)
    times = sorted(t for e in events for t in e[:2])
    figs = {a.name: a for a in sim_figures(two_hops)}
    for name in ("sim_joint_angles", "sim_ground_reaction"):
        ax = figs[name].figure.axes[0]
        assert _dotted_lines(ax) == pytest.approx(times)
        labels = [t.get_text().strip() for t in ax.texts]
        assert labels.count("hop 2") == 1 and "lift-off" in labels and "touchdown" in labels


def test_one_jump_has_one_pair_of_events(hops_leg):
    s = hops_leg.study
    r = simulate_jump(hops_leg, s.a, s.b, s.theta_e, controller="impedance")
    assert hop_events(r) == [(r.achieved["liftoff_time"], r.landing["touchdown_time"], 1)]
