"""MuJoCo as a second plant: the generated model against bp.Model (held-foot accelerations,
sensor read-back, virtual work of the torque map), 20 steps of every law on the default contact,
determinism, and the real-robot conditions on top. Skipped with a message without mujoco."""
import numpy as np
import pytest

import bipedpbc as bp

mujoco = pytest.importorskip("mujoco", reason="the MuJoCo plant needs: pip install 'bipedpbc[mujoco]'")
from bipedpbc.mujoco_plant import MujocoContact, MujocoWalker, mjcf  # noqa: E402


@pytest.fixture(scope="module")
def walker(gait):
    return MujocoWalker(gait.parameters)


def states(n, seed):
    rng = np.random.default_rng(seed)
    base = np.array([0.2, 0.9, 0.6, 1.0, 0.25])
    return [(base + 0.1 * rng.standard_normal(5), rng.standard_normal(5), 30 * rng.standard_normal(4)) for _ in range(n)]


def test_held_foot_accelerations_are_the_models(walker, model):
    for k, (q, dq, u) in enumerate(states(8, 1)):
        got = walker.held_accelerations(q, dq, u, stance=k % 2)
        want = model.forward_dynamics(q, dq, u)
        assert np.abs(got - want).max() <= 1e-6 * max(1.0, np.abs(want).max()), (k, got - want)


def test_sensors_read_back_q_and_the_torque_map_keeps_virtual_work(walker):
    for k, (q, dq, u) in enumerate(states(6, 2)):
        stance = k % 2
        walker.place(q, dq, stance)
        q_read, dq_read = walker.read(stance)
        assert np.abs(q_read - q).max() <= 1e-12 and np.abs(dq_read - dq).max() <= 1e-12
        walker.set_torque(u, stance)
        power_mj = sum(walker.data.ctrl[i] * walker.data.qvel[walker.model.actuator_trnid[i, 0]]
                       for i in range(walker.model.nu))
        assert power_mj == pytest.approx(u @ dq[:4], rel=1e-12, abs=1e-12)
        assert np.abs(walker.foot(stance)[1]) < 1e-12  # the stance foot rests on the ground


def test_the_model_follows_the_parameters(gait):
    other = bp.Parameters.rabbit()
    other.torso.mass = 20.0
    a, b = MujocoWalker(gait.parameters), MujocoWalker(other)
    assert b.model.body("torso").mass[0] == 20.0 and a.model.body("torso").mass[0] == gait.parameters.torso.mass
    assert 'timestep="0.00025"' in mjcf(gait.parameters)
    with pytest.raises(ValueError, match="cone"):
        mjcf(gait.parameters, MujocoContact(cone="square"))


@pytest.mark.parametrize("name", bp.CONTROLLERS)
def test_every_law_walks_twenty_steps_from_the_orbit(name, model, gait):
    r = bp.simulate(bp.make_controller(name, model, gait), *bp.orbit_state(model, gait), simulator="mujoco")
    assert r.status == "completed" and len(r.steps) == 20, r.reason
    for s in r.steps[-5:]:
        assert abs(s["period"] / gait.period - 1) <= 0.03 and abs(s["length"] / gait.step_length - 1) <= 0.03
    assert {"peak_stance_force", "stance_slip", "airborne"} <= set(r.summary()["steps"][0])
    assert r.settings["simulator"] == "mujoco" and tuple(r.settings["contact"]["solref"]) == MujocoContact().solref


def test_deterministic_bit_for_bit(model, gait):
    runs = [bp.simulate(bp.make_controller("pbc", model, gait), steps=3, simulator="mujoco") for _ in range(2)]
    for key in ("t", "q", "dq", "u", "lyapunov"):
        np.testing.assert_array_equal(getattr(runs[0], key), getattr(runs[1], key))


def test_real_robot_conditions_compose(model, gait):
    x = bp.orbit_state(model, gait)
    r = bp.simulate(bp.make_controller("ida-pbc", model, gait), *x, steps=2, simulator="mujoco", torque_limit=15.0,
                    delay_samples=1, velocity="filtered", encoder_resolution=1e-5)
    assert np.abs(r.u).max() <= 15.0 and r.peak_torque <= 15.0 and r.saturated_fraction > 0
    with pytest.raises(ValueError, match="control_period > 0"):
        bp.simulate(bp.make_controller("ida-pbc", model, gait), *x, simulator="mujoco", control_period=0.0)
    with pytest.raises(ValueError, match="whole number of MuJoCo timesteps"):
        bp.simulate(bp.make_controller("ida-pbc", model, gait), *x, simulator="mujoco", control_period=1.1e-4)
    with pytest.raises(ValueError, match="simulator must be one of rigid, mujoco"):
        bp.simulate(bp.make_controller("ida-pbc", model, gait), *x, simulator="bullet")



def test_ctrl_c_on_the_mujoco_plant_keeps_the_run_so_far(model, gait, interrupted_run):
    r = interrupted_run(lambda: bp.simulate(bp.make_controller("ida-pbc", model, gait), *bp.orbit_state(model, gait),
                                            steps=400, simulator="mujoco"), 0.5)
    assert r.t[-1] > 0.01


def test_a_torque_mujoco_cannot_apply_ends_the_run_and_says_so(model, gait, tmp_path, monkeypatch):
    """MuJoCo zeroes every control beyond 1e10 (and writes MUJOCO_LOG.TXT where the process runs):
    the plant ends the run instead, naming the torque; no log appears."""
    monkeypatch.chdir(tmp_path)

    class Huge(bp.Controller):
        def __init__(self, value):
            super().__init__(model, gait, "huge")
            self.value = value

        def torque(self, q, dq):
            return np.array([0.0, self.value, 0.0, 0.0])

    for value in (1e300, 2e10):
        r = bp.simulate(Huge(value), steps=2, simulator="mujoco")
        assert r.status == "solver_failure" and "u2 = " in r.reason and "MuJoCo cannot apply" in r.reason, r.reason
        assert len(r.steps) == 0
    ida = bp.make_controller("ida-pbc", model, gait, R1=1e12)
    r = bp.simulate(ida, steps=2, simulator="mujoco")
    assert r.status == "solver_failure" and "MuJoCo cannot apply" in r.reason, r.reason
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("bad", [dict(timestep=0), dict(timestep=1e-6), dict(timestep=float("nan")),
                                 dict(timestep="1"), dict(solref=(1.0,)), dict(solimp="abc"),
                                 dict(friction=-1.0), dict(foot_radius=float("inf"))])
def test_bad_contact_settings_are_refused_by_name(bad):
    (name,) = bad
    with pytest.raises(ValueError, match=f"mujoco {name} must be"):
        MujocoContact(**bad)
