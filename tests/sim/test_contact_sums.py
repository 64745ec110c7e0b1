"""The floor's force per leg from MuJoCo's contacts (pamleg.sim.contact_sums).

Three independent checks: against MuJoCo's own ``mj_contactForce`` contact by
contact on real landings (the peer), the compiled kernel against its plain
Python source, and properties on hand-made contacts (the sign of the geom
order, a frictionless contact's single row, the floor and other legs ignored).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import pamleg
from pamleg.motion.takeoff import plan_takeoff
from pamleg.sim import contact_sums as cs
from pamleg.sim.engine import Simulator, quiet_mujoco
from pamleg.sim.mjcf import build_model


def _peer(sim, d) -> tuple[np.ndarray, bool, bool, float]:
    """The foot force, on-ground, trunk contact and depth from ``mj_contactForce``."""
    f, on, trunk, depth = np.zeros(2), False, False, 0.0
    buf = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        g1, g2 = int(c.geom[0]), int(c.geom[1])
        depth = max(depth, -float(c.dist))
        if sim.floor_geom not in (g1, g2):
            continue
        other = g2 if g1 == sim.floor_geom else g1
        if other == sim.foot_geom:
            mujoco.mj_contactForce(sim.model, d, i, buf)
            world = buf[:3] @ np.asarray(c.frame).reshape(3, 3)  # f0 n + f1 t1 + f2 t2
            f += (-1.0 if g1 == sim.foot_geom else 1.0) * world[[0, 2]]
            on = on or buf[0] > 0.0
        elif other in sim.trunk_geoms:
            trunk = True
    return f, on, trunk, depth


@pytest.mark.parametrize("name", ["reference", "antagonistic"])
def test_a_landing_s_contact_equals_mujoco_s_contact_force(name):
    """Every step of a drop onto the foot, with a slide: the sums equal mj_contactForce's."""
    sim = build_model(pamleg.shipped_leg(name))
    s = Simulator(sim)
    tk = plan_takeoff(sim.leg)
    s.reset(tk.knee[0], tk.hip[0])
    s.data.qpos[sim.joint_qpos["trunk_z"]] += 0.02
    s.data.qvel[sim.joint_dof["trunk_x"]] = 0.6  # a tangential force too
    seen = 0
    with quiet_mujoco():
        for _ in range(400):
            s.step()
            got = s.contact()
            f, on, trunk, depth = _peer(sim, s.data)
            np.testing.assert_allclose(got.force, f, rtol=1e-12, atol=1e-9)
            assert (got.on_ground, got.trunk) == (on, trunk)
            assert got.depth == pytest.approx(depth, rel=1e-12, abs=1e-15)
            seen += got.on_ground and abs(f[0]) > 1e-3
    assert seen > 50  # the test saw the foot loaded, with friction


def _contacts(rows):
    """Hand-made contact arrays: rows of (g1, g2, dist, dim, efc address)."""
    n = len(rows)
    geom = np.array([[r[0], r[1]] for r in rows], np.int64).reshape(n, 2)
    dist = np.array([r[2] for r in rows], float)
    dim = np.array([r[3] for r in rows], np.int64)
    adr = np.array([r[4] for r in rows], np.int64)
    ang = 0.3
    frame = np.tile([0.0, 0.0, 1.0, math.cos(ang), math.sin(ang), 0.0, 0.0, 0.0, 0.0], (n, 1))
    frame[:, 6:] = np.cross(frame[:, 0:3], frame[:, 3:6])
    return geom, dist, frame, dim, adr


def _sums(kernel, contacts, efc, slot, kind, legs):
    out = (np.zeros(legs), np.zeros(legs), np.zeros(legs, bool), np.zeros(legs, bool),
           np.zeros(legs))
    kernel(*contacts, efc, 0, slot, kind, *out)
    return out


# geoms: 0 floor; leg 0: 1 trunk, 2 shank, 3 foot; leg 1: 4 trunk, 5 foot
SLOT, KIND = cs.geom_tables(6, 0, [{1: cs.TRUNK, 2: cs.OTHER, 3: cs.FOOT},
                                   {4: cs.TRUNK, 5: cs.FOOT}])


def test_geom_order_flips_the_sign_and_legs_stay_apart():
    efc = np.array([10.0, 2.0, -1.0, 4.0, 0.5, 0.25])
    kernel = cs.contact_sums.py_func if hasattr(cs.contact_sums, "py_func") else cs.contact_sums
    a = _sums(kernel, _contacts([(0, 3, -1e-3, 3, 0)]), efc, SLOT, KIND, 2)
    b = _sums(kernel, _contacts([(3, 0, -1e-3, 3, 0)]), efc, SLOT, KIND, 2)
    np.testing.assert_allclose([a[0][0], a[1][0]], [-b[0][0], -b[1][0]], rtol=1e-15)
    assert a[1][0] == pytest.approx(10.0)  # the normal (0, 0, 1) carries f0
    # x: f1 on t1 = (cos, sin, 0) and f2 = -1 on t2 = n x t1 = (-sin, cos, 0)
    assert a[0][0] == pytest.approx(2.0 * math.cos(0.3) + math.sin(0.3))
    assert a[2][0] and not a[2][1] and a[4][0] == pytest.approx(1e-3)
    both = _sums(kernel, _contacts([(0, 3, -1e-3, 3, 0), (5, 0, -2e-3, 3, 3),
                                    (0, 4, -3e-3, 3, -1)]), efc, SLOT, KIND, 2)
    assert both[1][1] == pytest.approx(-4.0) and both[3][1] and not both[3][0]
    assert both[4][1] == pytest.approx(3e-3)


def test_a_frictionless_contact_reads_its_normal_row_only():
    efc = np.array([7.0, 100.0, 100.0])  # the next rows belong to another constraint
    kernel = cs.contact_sums.py_func if hasattr(cs.contact_sums, "py_func") else cs.contact_sums
    fx, fz, on, _, _ = _sums(kernel, _contacts([(0, 3, 0.0, 1, 0)]), efc, SLOT, KIND, 2)
    assert (fx[0], fz[0], on[0]) == (0.0, 7.0, True)
    fx, fz, on, _, _ = _sums(kernel, _contacts([(0, 3, 0.0, 3, -1)]), efc, SLOT, KIND, 2)
    assert (fx[0], fz[0], on[0]) == (0.0, 0.0, False)  # no constraint rows: no force


def test_compiled_equals_plain_python():
    if not cs.compile_kernels():
        pytest.skip("numba not available")
    rng = np.random.default_rng(3)
    rows = [(int(g1), int(g2), float(rng.normal(0, 1e-3)), 3, 3 * k)
            for k, (g1, g2) in enumerate(rng.integers(0, 6, (12, 2)))]
    contacts = _contacts(rows)
    efc = rng.normal(0, 5, 3 * len(rows))
    fast = _sums(cs.contact_sums, contacts, efc, SLOT, KIND, 2)
    slow = _sums(cs.contact_sums.py_func, contacts, efc, SLOT, KIND, 2)
    for x, y in zip(fast, slow, strict=True):
        np.testing.assert_allclose(x, y, rtol=1e-13, atol=1e-12)


def test_no_contact_is_no_force():
    kernel = cs.contact_sums.py_func if hasattr(cs.contact_sums, "py_func") else cs.contact_sums
    fx, fz, on, trunk, depth = _sums(kernel, _contacts([]), np.zeros(0), SLOT, KIND, 2)
    assert not (fx.any() or fz.any() or on.any() or trunk.any() or depth.any())
