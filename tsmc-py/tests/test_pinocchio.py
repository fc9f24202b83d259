"""An external dynamics reference: tsmc.Plant's M, C·q̇ and G, and the core's Y·A,
against Pinocchio (RNEA/CRBA) for random planar chains of 1 to 6 links.

The chain, as tsmc models it: revolute joints about z, link i along its own x axis
from joint i to joint i+1 (length l_i), centre of mass at c_i along it, mass m_i,
inertia I_i about the centre of mass (about z), gravity g along the base's −y; joint
angles relative, q = 0 the chain stretched along the base's x. In the URDF below: joint
i+1's origin is (l_i, 0, 0) in link i's frame, link i's inertial origin (c_i, 0, 0) with
izz = I_i (ixx = iyy = I_i too, which planar motion about z never sees), and
Pinocchio's gravity set to (0, −g, 0).

The planar model's lumped parameters (tsmc_core::PlanarParams::parameters), per link,
with M_i = Σ_{k>i} m_k the mass beyond link i:
    J_i = I_i + m_i c_i² + M_i l_i²,   μ_i = m_i c_i + M_i l_i,   v_i = viscous friction,
A = [J_1…J_N, μ_1…μ_N, v_1…v_N]. Friction is zero in the URDF (Pinocchio has none): the
Y·A check adds v_i q̇_i to Pinocchio's side.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import tsmc

# Tolerance: both sides evaluate the same closed-form quantities in f64 with different
# operation orders (RNEA recursions against tsmc's closed-form sums); entries are O(10)
# for these masses and lengths, and 1e-10 absolute is ~1e5 ulp at that scale, far below
# what a wrong sign, factor or index would give (≥ 1e-2 for these random parameters).
ATOL = 1e-10


def urdf(links, name="chain"):
    parts = [f'<robot name="{name}">', '<link name="base"/>']
    parent = "base"
    for i, l in enumerate(links):
        inertia = l["inertia"]
        parts.append(
            f'<link name="l{i}"><inertial><origin xyz="{l["com"]!r} 0 0"/>'
            f'<mass value="{l["mass"]!r}"/>'
            f'<inertia ixx="{inertia!r}" iyy="{inertia!r}" izz="{inertia!r}" ixy="0" ixz="0" iyz="0"/>'
            f"</inertial></link>"
        )
        offset = 0.0 if i == 0 else links[i - 1]["length"]
        parts.append(
            f'<joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="l{i}"/>'
            f'<origin xyz="{offset!r} 0 0"/><axis xyz="0 0 1"/>'
            f'<limit lower="-10" upper="10" effort="1000" velocity="1000"/></joint>'
        )
        parent = f"l{i}"
    parts.append("</robot>")
    return "\n".join(parts)


def random_chain(rng, n):
    links = []
    for _ in range(n):
        length = rng.uniform(0.2, 1.0)
        links.append(dict(
            mass=rng.uniform(0.3, 3.0),
            length=length,
            com=rng.uniform(0.1, 0.9) * length,
            inertia=rng.uniform(0.005, 0.3),
            friction=0.0,
        ))
    return links


def scenario_of(links, g):
    n = len(links)
    zeros = [[0.0, 0.0]] * n
    s = tsmc.Scenario.section4().to_dict()
    s.update(
        arm={"model": "planar", "g": g, "links": links},
        initial={"q": 0.0, "qd": 0.0},
        reference={"offset": 0.0, "amplitude": zeros, "omega": zeros, "phase": zeros},
    )
    s["controller"].update(
        lambda_=None, a_hat0=[0.0] * (3 * n), adaptation=0.5, **{"lambda": 10.0, "k": 1.5, "rho": 0.1}
    )
    del s["controller"]["lambda_"]
    s["precision"] = "f64"
    # Section 4's motion limits are for its two joints (used by optimise-reference only)
    del s["limits"]
    return tsmc.Scenario.from_dict(s)


def lumped(links):
    n = len(links)
    j, mu, v = np.zeros(n), np.zeros(n), np.zeros(n)
    beyond = 0.0
    for i in reversed(range(n)):
        l = links[i]
        j[i] = l["inertia"] + l["mass"] * l["com"] ** 2 + beyond * l["length"] ** 2
        mu[i] = l["mass"] * l["com"] + beyond * l["length"]
        v[i] = l["friction"]
        beyond += l["mass"]
    return np.concatenate([j, mu, v])


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6])
def test_planar_chain_against_pinocchio(n):
    rng = np.random.default_rng(1000 + n)
    g = 9.81
    for trial in range(3):
        links = random_chain(rng, n)
        model = pin.buildModelFromXML(urdf(links))
        model.gravity.linear = np.array([0.0, -g, 0.0])
        data = model.createData()
        s = scenario_of(links, g)
        plant, ctl = tsmc.Plant(s), tsmc.Controller(s)
        np.testing.assert_allclose(plant.parameters, lumped(links), rtol=0, atol=1e-12)
        for _ in range(5):
            q, qd = rng.uniform(-np.pi, np.pi, n), rng.uniform(-2.0, 2.0, n)
            qd_r, qdd_r = rng.uniform(-2.0, 2.0, n), rng.uniform(-5.0, 5.0, n)
            m_ref = pin.crba(model, data, q)
            m_ref = np.triu(m_ref) + np.triu(m_ref, 1).T  # CRBA fills the upper triangle
            g_ref = pin.computeGeneralizedGravity(model, data, q)
            c_ref = pin.computeCoriolisMatrix(model, data, q, qd)
            np.testing.assert_allclose(plant.mass_matrix(q), m_ref, rtol=0, atol=ATOL)
            np.testing.assert_allclose(plant.gravity(q), g_ref, rtol=0, atol=ATOL)
            # C itself is not unique; C·q̇ is (RNEA at zero acceleration minus gravity)
            cqd_ref = pin.rnea(model, data, q, qd, np.zeros(n)) - g_ref
            np.testing.assert_allclose(plant.coriolis(q, qd) @ qd, cqd_ref, rtol=0, atol=ATOL)
            # both choices of C make Ṁ − 2C skew: Pinocchio's C equals tsmc's here
            np.testing.assert_allclose(plant.coriolis(q, qd), c_ref, rtol=0, atol=ATOL)
            # the core's regressor: Y(q, q̇, q̇r, q̈r)·A = M q̈r + C q̇r + G (+ F = 0)
            y = ctl.regressor(q, qd, qd_r, qdd_r)
            assert y.shape == (n, 3 * n)
            rhs = m_ref @ qdd_r + c_ref @ qd_r + g_ref
            np.testing.assert_allclose(y @ lumped(links), rhs, rtol=0, atol=ATOL)


def test_friction_column_is_viscous():
    rng = np.random.default_rng(7)
    links = random_chain(rng, 3)
    for l in links:
        l["friction"] = rng.uniform(0.05, 0.5)
    s = scenario_of(links, 9.81)
    ctl, plant = tsmc.Controller(s), tsmc.Plant(s)
    qd = np.array([0.3, -1.2, 2.0])
    z = np.zeros(3)
    # with q̇r = q̈r = 0 and no gravity contribution removed: Y·A − G = F(q̇) = v ∘ q̇
    y = ctl.regressor(z, qd, z, z)
    np.testing.assert_allclose(y @ lumped(links) - plant.gravity(z), [l["friction"] * w for l, w in zip(links, qd)],
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(plant.friction(qd), [l["friction"] * w for l, w in zip(links, qd)], rtol=0, atol=1e-15)
