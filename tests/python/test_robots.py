"""Every shipped robot against the SymPy reference built from its own description file, and the
Python face of robot descriptions (bp.robots, bp.Model.from_file, RobotModel)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import bipedpbc as bp
import reference_robot as rr

ROBOTS = sorted(bp.robots())


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    path = bp.robots()[request.param]
    return bp.RobotModel.from_file(path), rr.derive(path)


def states(dof, count=8, seed=0):
    rng = np.random.default_rng(seed + dof)
    for _ in range(count):
        yield rng.uniform(-0.7, 0.7, dof), rng.uniform(-2.0, 2.0, dof)


def test_shipped_robots_are_the_three_documented():
    assert ROBOTS == ["rabbit", "seven_link", "three_link"]
    dofs = {name: bp.RobotDescription.load(path).dof for name, path in bp.robots().items()}
    assert dofs == {"rabbit": 5, "seven_link": 7, "three_link": 3}


def test_dynamics_match_the_sympy_reference(robot):
    model, ref = robot
    for q, dq in states(model.dof):
        M = np.asarray(ref["M"](q), float)
        np.testing.assert_allclose(model.mass_matrix(q), M, rtol=0, atol=1e-12 * np.abs(M).max())
        C = np.asarray(ref["C"](q, dq), float)
        np.testing.assert_allclose(model.coriolis_matrix(q, dq), C, rtol=0, atol=1e-11 * (1 + np.abs(C).max()))
        G = np.asarray(ref["G"](q), float).ravel()
        np.testing.assert_allclose(model.gravity_vector(q), G, rtol=0, atol=1e-11 * (1 + np.abs(G).max()))
        assert model.kinetic_energy(q, dq) == pytest.approx(float(ref["KE"](q, dq)), rel=1e-12)
        assert model.potential_energy(q) == pytest.approx(float(ref["V"](q)), rel=1e-12, abs=1e-12)
        assert model.theta(q) == pytest.approx(float(ref["theta"](q)), abs=1e-14)


def test_points_and_link_coms_are_named_and_placed_as_the_reference(robot):
    model, ref = robot
    q, _ = next(states(model.dof))
    points, coms = model.points(q), model.link_coms(q)
    assert list(points) == model.description.point_names
    assert set(points) == set(ref["points"]) | {"stance_foot"}
    for name, p in points.items():
        np.testing.assert_allclose(p, np.asarray(ref["points"][name](q), float).ravel(), atol=1e-14)
    assert list(coms) == model.link_names
    for name, c in coms.items():
        np.testing.assert_allclose(c, np.asarray(ref["link_coms"][name](q), float).ravel(), atol=1e-14)


def test_impact_matches_the_schur_complement_and_conserves_momentum(robot):
    model, ref = robot
    for q, dq in states(model.dof, seed=3):
        r = model.impact(q, dq)
        q_plus, dq_plus, F = rr.impact(ref, q, dq)
        np.testing.assert_array_equal(r["q_plus"], q_plus)
        np.testing.assert_allclose(r["dq_plus"], dq_plus, rtol=0, atol=1e-10 * (1 + np.abs(dq).max()))
        np.testing.assert_allclose(r["impulse"], F, rtol=0, atol=1e-10 * (1 + np.abs(F).max()))
        # Extended momentum conservation: Me (dqe+ - dqe-) is the impulse through the foot, E' F.
        Me, E = np.asarray(ref["Me"](q), float), np.asarray(ref["E"](q), float)
        after = np.concatenate([rr.relabel(ref, r["dq_plus"]), r["liftoff_velocity"]])
        before = np.concatenate([dq, [0.0, 0.0]])
        np.testing.assert_allclose(Me @ (after - before), E.T @ r["impulse"], atol=1e-9 * (1 + np.abs(Me @ before).max()))


def test_passive_energy_rate_is_zero(robot):
    model, _ = robot
    for q, dq in states(model.dof, seed=5):
        ddq = model.forward_dynamics(q, dq, np.zeros(model.dof - 1))
        h = 1e-6
        dM = (model.mass_matrix(q + h * dq) - model.mass_matrix(q - h * dq)) / (2 * h)
        rate = dq @ model.mass_matrix(q) @ ddq + 0.5 * dq @ dM @ dq + model.gravity_vector(q) @ dq
        assert abs(rate) < 1e-6 * (1 + abs(model.energy(q, dq)))


def test_ph_form_identities(robot):
    model, ref = robot
    for q, dq in states(model.dof, seed=7):
        p = model.momenta(q, dq)
        f = model.ph_form(q, p)
        M = np.asarray(ref["M"](q), float)
        np.testing.assert_allclose(f["T"] @ f["T"].T @ M, np.eye(model.dof), atol=1e-11)
        np.testing.assert_allclose(f["grad_V"], np.asarray(ref["G"](q), float).ravel(), atol=1e-10)
        assert f["dT"].shape == (model.dof - 1, model.dof, model.dof)
        # The pH flow is the Lagrangian one: dq = T p, and dp/dt of p = T^-1 dq carried along
        # M ddq + C dq + G = B u (central differences).
        u = np.linspace(-10.0, 10.0, model.dof - 1)
        dq_ph, dp_ph = model.ph_dynamics(q, p, u)
        np.testing.assert_allclose(dq_ph, dq, atol=1e-12 * (1 + np.abs(dq).max()))
        ddq = model.forward_dynamics(q, dq, u)
        h = 1e-6
        dp = (model.momenta(q + h * dq, dq + h * ddq) - model.momenta(q - h * dq, dq - h * ddq)) / (2 * h)
        np.testing.assert_allclose(dp_ph, dp, atol=1e-6 * (1 + np.abs(dp).max()))


def test_model_from_file_gives_rabbits_model_for_five_links():
    m = bp.Model.from_file(bp.robots()["rabbit"])
    assert isinstance(m, bp.Model) and m.dof == 5
    assert m.parameters.torso.mass == bp.Parameters.rabbit().torso.mass
    q = np.array([0.1, -0.2, 0.3, 0.2, 0.05])
    np.testing.assert_array_equal(m.mass_matrix(q), bp.Model().mass_matrix(q))
    general = bp.RobotModel.from_file(bp.robots()["rabbit"])
    np.testing.assert_allclose(general.mass_matrix(q), m.mass_matrix(q), rtol=1e-13)
    assert list(m.link_coms(q)) == general.link_names
    for name, c in m.link_coms(q).items():
        np.testing.assert_allclose(c, general.link_coms(q)[name], atol=1e-15)
    for name in ("three_link", "seven_link"):
        other = bp.Model.from_file(bp.robots()[name])
        assert isinstance(other, bp.RobotModel) and other.description.name == name


def test_gait_default_by_robot_name():
    assert bp.Gait.default("rabbit").period == bp.Gait.default().period
    assert isinstance(bp.Gait.default("rabbit"), bp.Gait)
    for name in ("three_link", "seven_link"):
        gait = bp.Gait.default(name)
        assert isinstance(gait, bp.RobotGait) and gait.robot.name == name and gait.dof == gait.robot.dof
    with pytest.raises(bp.Error, match="unknown robot 'cassie'"):
        bp.Gait.default("cassie")


def test_bad_input_is_refused_by_name(tmp_path):
    model = bp.RobotModel.from_file(bp.robots()["seven_link"])
    with pytest.raises(ValueError, match=r"q must have shape \(7,\), got \(5,\)"):
        model.mass_matrix(np.zeros(5))
    with pytest.raises(ValueError, match="u must have shape"):
        model.forward_dynamics(np.zeros(7), np.zeros(7), np.zeros(7))
    with pytest.raises(ValueError, match="NaN"):
        model.gravity_vector(np.array([0, 0, 0, np.nan, 0, 0, 0]))
    doc = json.loads(Path(bp.robots()["seven_link"]).read_text(encoding="utf-8"))
    doc["legs"]["swing"][2]["length"] = 0.2
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(bp.Error, match=r"legs.swing\[2\].length = 0.2 differs from legs.stance\[2\].length = 0.15"):
        bp.RobotModel.from_file(bad)
    with pytest.raises(bp.Error, match="bad.json"):
        bp.Model.from_file(bad)
    doc = json.loads(Path(bp.robots()["three_link"]).read_text(encoding="utf-8"))
    doc["torso"]["mass"] = -1
    bad.write_text(json.dumps(doc))
    with pytest.raises(bp.Error, match="torso.mass = -1 is invalid"):
        bp.RobotDescription.load(bad)


def test_description_round_trip(tmp_path):
    for name, path in bp.robots().items():
        d = bp.RobotDescription.load(path)
        d.save(tmp_path / f"{name}.json")
        again = bp.RobotDescription.load(tmp_path / f"{name}.json")
        assert again.to_json() == d.to_json()
        assert again.torque_limits == d.torque_limits and len(again.torque_limits) == d.dof - 1


def test_robot_law_on_rabbit_gives_the_controllers_torques():
    gait = bp.Gait.default()
    robot = bp.RobotModel(bp.RobotDescription.from_parameters(gait.parameters))
    model = bp.Model(gait.parameters)
    q, dq = bp.orbit_state(model, gait)
    q = q + np.array([0.01, -0.02, 0.015, 0.0, 0.01])
    for law in bp.CONTROLLERS:
        gains = bp.controller_gains(law, gait)
        g1, g2 = (gains["R1"], gains["R2"]) if law == "ida-pbc" else (gains["Kp"], gains["Kd"])
        generic = bp.RobotLaw(robot, law, gait.alpha, gait.theta_plus, gait.theta_minus, g1, g2)
        assert generic.name == law
        out = generic.compute(q, dq)
        np.testing.assert_allclose(out["u"], bp.make_controller(law, model, gait).compute(q, dq).u, rtol=1e-9, atol=1e-9)


def test_robot_law_on_seven_links_and_its_errors():
    robot = bp.RobotModel.from_file(bp.robots()["seven_link"])
    alpha = np.zeros((6, 7))
    out = bp.RobotLaw(robot, "ida-pbc", alpha, -0.2, 0.2, np.eye(6), np.eye(6)).compute(np.full(7, 0.05), np.zeros(7))
    assert out["u"].shape == (6,) and np.all(np.isfinite(out["u"])) and out["lyapunov_rate"] <= 0
    with pytest.raises(ValueError, match=r"alpha must have shape \(6, 7\)"):
        bp.RobotLaw(robot, "pd", np.zeros((4, 7)), -0.2, 0.2, np.eye(6), np.eye(6))
    with pytest.raises(bp.Error, match="gain Kd is invalid"):
        bp.RobotLaw(robot, "pbc", alpha, -0.2, 0.2, np.eye(6), -np.eye(6))
    with pytest.raises(bp.Error, match="unknown control law"):
        bp.RobotLaw(robot, "lqr", alpha, -0.2, 0.2, np.eye(6), np.eye(6))
    with pytest.raises(bp.Error, match="theta- must be greater"):
        bp.RobotLaw(robot, "pd", alpha, 0.2, -0.2, np.eye(6), np.eye(6))


@pytest.mark.parametrize("name", sorted(bp.robots()))
def test_shipped_gaits_are_paths_that_load(name):
    gait = bp.load_gait(bp.SHIPPED_GAITS[name])
    assert gait.to_json() == bp.Gait.default(name).to_json()
