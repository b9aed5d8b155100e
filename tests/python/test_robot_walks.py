"""Gaits and walks of the robots other than RABBIT: the shipped gaits meet their design, the zero
dynamics agree with the simulator, and every controller walks each robot 20 steps from the
documented off-orbit start (the C++ suite checks RobotSimulator<5> against RABBIT's Simulator)."""
from __future__ import annotations

import json

import numpy as np
import pytest

import bipedpbc as bp
from bipedpbc.gait_design import design_gait, evaluate, spec_of, verify_gait

OTHERS = ("three_link", "seven_link")
THREE = ("ida-pbc", "pbc", "io-lin")  # the paper's controllers; pd is the baseline


@pytest.fixture(scope="module", params=OTHERS)
def shipped(request):
    gait = bp.Gait.default(request.param)
    return bp.RobotModel(gait.robot), gait


def test_shipped_gaits_meet_their_design(shipped):
    model, gait = shipped
    spec = spec_of(gait)
    assert spec.period == pytest.approx(gait.period, abs=1e-6) and spec.step_length == pytest.approx(gait.step_length, abs=1e-6)
    assert spec.torque_limits == tuple(gait.robot.torque_limits)  # design-gait --robot: each joint's limit
    checks = verify_gait(model, gait, spec)
    assert all(c["ok"] for c in checks.values()), {k: c for k, c in checks.items() if not c["ok"]}
    gait.check_against(model)
    a = bp.RobotZeroDynamics(model, gait).analysis
    assert a.periodic and 0 < a.delta2 <= spec.max_delta2 + 1e-9 and a.invariance_error < 1e-12


def test_rigid_legs_scuff_and_jointed_legs_clear(shipped):
    model, gait = shipped
    foot_z = bp.RobotZeroDynamics(model, gait).sample(201)["swing_foot"][1:-1, 1]
    if gait.robot.name == "three_link":
        assert foot_z.min() < -0.01  # through the ground mid-step: ignored, as in Grizzle et al. (2001)
    else:
        assert foot_z.min() > 0


def test_zero_dynamics_period_is_the_simulated_one(shipped):
    # On the orbit the closed loop stays on the zero dynamics: CVODE's steps against the quadrature.
    model, gait = shipped
    a = bp.RobotZeroDynamics(model, gait).analysis
    r = bp.simulate(bp.make_controller("io-lin", model, gait), *bp.orbit_state(model, gait), steps=3,
                    control_period=0.0)
    assert r.status == "completed"
    for s in r.steps:
        assert abs(s["period"] - a.period) < 1e-6 and abs(s["length"] - a.step_length) < 1e-8


@pytest.mark.parametrize("control_period", [1e-3, 0.0])
def test_every_controller_walks_20_steps_from_the_off_orbit_start(shipped, control_period):
    model, gait = shipped
    q0, dq0 = bp.off_orbit_state(model, gait)
    on = bp.orbit_state(model, gait)
    np.testing.assert_allclose(q0[:-1] - on[0][:-1], [0.02, -0.02, 0.03, 0.05, 0.03, 0.05][:model.dof - 1], atol=1e-12)
    np.testing.assert_allclose(dq0, 0.9 * on[1], rtol=1e-12)
    for name in THREE:
        r = bp.simulate(bp.make_controller(name, model, gait), q0, dq0, steps=20, control_period=control_period)
        assert r.status == "completed" and len(r.steps) == 20, (name, r.reason)
        for s in r.steps[-5:]:
            assert abs(s["period"] - gait.period) < 5e-3 * gait.period, (name, s["index"])
            assert abs(s["length"] - gait.step_length) < 5e-3 * gait.step_length, (name, s["index"])
        assert r.q.shape == (len(r.t), model.dof) and r.u.shape == (len(r.t), model.dof - 1)


def test_robot_controller_gains_and_refusals():
    gait = bp.Gait.default("three_link")
    model = bp.RobotModel(gait.robot)
    c = bp.make_controller("ida-pbc", model, gait, R1=50)
    assert isinstance(c, bp.RobotController)
    np.testing.assert_array_equal(c.gains["R1"], 50 * np.eye(2))
    np.testing.assert_array_equal(c.gains["R2"], 200 * np.eye(2))
    with pytest.raises(bp.Error, match="controller pbc has no gain 'R1'; its gains are Kp, Kd"):
        bp.make_controller("pbc", model, gait, R1=1)
    with pytest.raises(bp.Error, match="unknown controller 'lqr'"):
        bp.make_controller("lqr", model, gait)
    with pytest.raises(ValueError, match="torque_limit, noise_std not available for three_link"):
        bp.simulate(c, torque_limit=150.0, noise_std=1e-3)
    with pytest.raises(bp.Error, match="the gait is for a robot with 3 coordinates, the model has 7"):
        bp.RobotZeroDynamics(bp.RobotModel.from_file(bp.robots()["seven_link"]), gait)
    slow = bp.simulate(c, bp.off_orbit_state(model, gait)[0], 0.2 * bp.off_orbit_state(model, gait)[1])
    assert slow.status == "fell" and slow.reason


def test_robot_gait_files(tmp_path):
    gait = bp.Gait.default("seven_link")
    gait.save(tmp_path / "g.json")
    again = bp.load_gait(tmp_path / "g.json")
    assert isinstance(again, bp.RobotGait) and again.to_json() == gait.to_json()
    assert isinstance(bp.load_gait(_rabbit_file(tmp_path)), bp.Gait)
    doc = json.loads(gait.to_json())
    doc["alpha"] = doc["alpha"][:4]
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(bp.Error, match=r'"alpha" must be a 6 x 7 array'):
        bp.RobotGait.load(tmp_path / "bad.json")
    with pytest.raises(bp.Error, match="load it as a RobotGait"):
        bp.Gait.load(tmp_path / "g.json")
    with pytest.raises(ValueError, match=r"alpha must have shape \(6, 7\)"):
        gait.alpha = np.zeros((4, 7))


def _rabbit_file(tmp_path):
    path = tmp_path / "rabbit_gait.json"
    bp.Gait.default().save(path)
    return path


# design_gait accepts a gait whose largest constraint violation is at most this (gait_design.py).
ACCEPTED_VIOLATION = 1e-6


def _multipliers(model, free, spec, h=1e-6):
    """The Lagrange multipliers of the cost at `free` over the equality and the active inequality
    constraints (least squares on central-difference gradients), the relative residual of
    grad cost = sum_i lambda_i grad g_i, and how many inequalities are active."""
    e0 = evaluate(model, free, spec)
    active = np.flatnonzero(e0.ineq < ACCEPTED_VIOLATION)
    x0 = free.ravel()
    grad, jac = np.zeros(x0.size), np.zeros((e0.eq.size + active.size, x0.size))
    for i in range(x0.size):
        side = []
        for step in (h, -h):
            x = x0.copy()
            x[i] += step
            side.append(evaluate(model, x.reshape(free.shape), spec))
        grad[i] = (side[0].cost - side[1].cost) / (2 * h)
        jac[:, i] = (np.concatenate([side[0].eq, side[0].ineq[active]])
                     - np.concatenate([side[1].eq, side[1].ineq[active]])) / (2 * h)
    lam = np.linalg.lstsq(jac.T, grad, rcond=None)[0]
    return lam, np.linalg.norm(jac.T @ lam - grad) / np.linalg.norm(grad), active.size


def test_design_gait_finds_the_shipped_three_link_gait_again():
    """Run again, the optimizer ends at a gait as good as the shipped one, and the shipped gait is a
    local optimum it does not leave. Not bit for bit: on this flat optimum SLSQP's stopping point
    moves with the last bits of numpy's and the CPU's arithmetic (alpha by about 1e-5 between two
    machines with the same versions), while the cost moves by far less than the tolerance below."""
    shipped = bp.Gait.default("three_link")
    model = bp.RobotModel(shipped.robot)
    spec = spec_of(shipped)
    free = np.asarray(shipped.alpha)[:, 2:]
    cost = evaluate(model, free, spec).cost
    assert cost == pytest.approx(json.loads(shipped.design_json)["result"]["cost"], rel=1e-12)

    # First-order optimality of the shipped gait: the cost's gradient is a combination of the
    # active constraints' gradients (to the accuracy of SLSQP's stop, about 4e-6 here), with
    # non-negative weights on the inequalities.
    lam, residual, inequalities = _multipliers(model, free, spec)
    assert residual < 1e-4
    assert np.all(lam[2:] >= -1e-6 * np.abs(lam).max()) and inequalities >= 1  # to the gradients' accuracy
    # The flatness: a gait that meets every constraint to the accepted violation can cost at most
    # sum |lambda_i| * violation less or more than the optimum (to first order).
    tol = float(np.abs(lam).sum()) * ACCEPTED_VIOLATION
    assert tol < 1e-4 * cost  # the bound says something: 7e-6 of the cost for this gait

    redesigned = design_gait(model, spec, progress=lambda s: None)
    assert isinstance(redesigned, bp.RobotGait)
    assert abs(redesigned.period - spec.period) < 1e-6 and abs(redesigned.step_length - spec.step_length) < 1e-6
    failed = {k: c for k, c in verify_gait(model, redesigned, spec).items() if not c["ok"]}
    assert not failed
    assert abs(evaluate(model, np.asarray(redesigned.alpha)[:, 2:], spec).cost - cost) <= tol

    restarted = design_gait(model, spec, initial=free, progress=lambda s: None)
    assert abs(evaluate(model, np.asarray(restarted.alpha)[:, 2:], spec).cost - cost) <= tol


def test_bad_gait_files_and_arguments_are_named(tmp_path):
    gait = bp.Gait.default("three_link")
    doc = json.loads(gait.to_json())
    doc["robot"] = "x"
    (tmp_path / "robot_text.json").write_text(json.dumps(doc))
    with pytest.raises(bp.Error, match=r"robot_text.json.*give \"robot\" \(a robot description object\) or"):
        bp.RobotGait.load(tmp_path / "robot_text.json")
    rabbit = json.loads(bp.Gait.default().to_json())
    rabbit["parameters"] = "x"
    with pytest.raises(bp.Error, match=r'"parameters" \(the robot model\) must be an object$'):
        bp.Gait.from_json(json.dumps(rabbit))  # no hint at RobotGait: the file has no "robot"
    with pytest.raises(bp.Error, match=r"rabbit_gait.json.*load it as a bipedpbc.Gait"):
        bp.RobotGait.load(_rabbit_file(tmp_path))
    c = bp.make_controller("pd", bp.RobotModel(gait.robot), gait)
    with pytest.raises(TypeError, match="steps must be an integer, got 2.5"):
        bp.simulate(c, steps=2.5)
    with pytest.raises(bp.Error, match="ask for fewer steps or record = false"):
        bp.simulate(c, steps=100000)


def test_the_other_robots_example_runs(capsys):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "examples" / "python" / "other_robots.py"
    spec = importlib.util.spec_from_file_location("other_robots", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    example.walk("three_link")
    example.design_three_link()
    out = capsys.readouterr().out
    assert out.count("three_link") == 4 and out.count(": completed") == 3 and "every check passes" in out
