"""A control law written in Python (a bp.Controller subclass) runs through the C++ simulator like
the built-in laws: the worked example of examples/python/python_controller.py against the
registry's C++ "pd", errors raised in Python code, and one controller shared by threads."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

import bipedpbc as bp

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "python" / "python_controller.py"


def _example():
    spec = importlib.util.spec_from_file_location("python_controller", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def setup():
    gait = bp.Gait.default()
    model = bp.Model(gait.parameters)
    gains = bp.controller_gains("pd", gait)
    return model, gait, _example().NumpyPd(model, gait, gains["Kp"], gains["Kd"])


def test_torque_matches_the_cpp_law(setup):
    model, gait, law = setup
    builtin = bp.make_controller("pd", model, gait)
    q, dq = bp.off_orbit_state(model, gait)
    for k in range(5):  # states along the start of a walk
        out, ref = law.compute(q, dq), builtin.compute(q, dq)
        np.testing.assert_allclose(out.u, ref.u, rtol=1e-12, atol=1e-9)
        # The base class fills y, dy from the gait's Bezier sums, the built-in law from its power-basis
        # copy of h_d: equal to rounding (a few units in the last place of h_d ~ 1 and of dy).
        np.testing.assert_allclose(out.y, ref.y, rtol=0, atol=1e-14)
        np.testing.assert_allclose(out.dy, ref.dy, rtol=1e-14, atol=1e-14)
        assert out.lyapunov == 0.0  # it defines no lyapunov()
        assert law.name == "numpy-pd"
        q, dq = q + 1e-2 * dq, dq + 1e-2 * model.forward_dynamics(q, dq, ref.u)


def test_walks_like_the_cpp_law(setup):
    model, gait, law = setup
    mine = bp.simulate(law, steps=5)
    builtin = bp.simulate(bp.make_controller("pd", model, gait), steps=5)
    assert mine.status == builtin.status == "completed"
    assert mine.controller == "numpy-pd"
    # Same law, rounding apart (numpy's and Eigen's matrix products): the same walk.
    for a, b in zip(mine.steps, builtin.steps):
        assert abs(a["period"] - b["period"]) < 1e-9 and abs(a["length"] - b["length"]) < 1e-9
    assert mine.t.shape == builtin.t.shape


def test_lyapunov_override_is_recorded(setup):
    model, gait, _ = setup

    class Zero(bp.Controller):
        def torque(self, q, dq):
            return np.zeros(4)

        def lyapunov(self, q, dq):
            return float(q[4])

    law = Zero(model, gait)
    q, dq = bp.orbit_state(model, gait)
    assert law.compute(q, dq).lyapunov == q[4]
    result = bp.simulate(law, steps=1)  # falls without torque: recorded, not raised
    assert result.status == "fell"
    # At every control instant (the last sample is the fall, between instants: the held value).
    np.testing.assert_array_equal(result.lyapunov[:-1], result.q[:-1, 4])


def test_python_errors_surface_in_python(setup):
    model, gait, _ = setup

    class Broken(bp.Controller):
        def torque(self, q, dq):
            raise ZeroDivisionError("in the user's law")

    with pytest.raises(ZeroDivisionError, match="in the user's law"):
        bp.simulate(Broken(model, gait), steps=1)

    class WrongShape(bp.Controller):
        def torque(self, q, dq):
            return np.zeros(3)

    with pytest.raises(ValueError, match="torque"):
        WrongShape(model, gait).compute(*bp.orbit_state(model, gait))

    class NoTorque(bp.Controller):
        pass

    with pytest.raises(TypeError, match="torque"):
        NoTorque(model, gait).compute(*bp.orbit_state(model, gait))


def test_one_python_law_shared_by_threads(setup, in_threads):
    _, _, law = setup
    serial = bp.simulate(law, steps=2)
    for r in in_threads(lambda: bp.simulate(law, steps=2), 3):
        np.testing.assert_array_equal(r.q, serial.q)
        np.testing.assert_array_equal(r.u, serial.u)


def test_studies_run_a_python_law(setup):
    from bipedpbc.studies import run_case

    model, gait, law = setup
    gains = bp.controller_gains("pd", gait)
    make = _example().NumpyPd
    row = run_case(lambda m, g: make(m, g, gains["Kp"], gains["Kd"]), 0.1, 3, steps=3)
    builtin = run_case("pd", 0.1, 3, steps=3)
    assert row["controller"] == "numpy-pd" and row["status"] == builtin["status"] == "completed"
    assert abs(row["period_error"] - builtin["period_error"]) < 1e-9
    with pytest.raises(ValueError, match="factory takes no gain"):
        run_case(lambda m, g: law, 0.0, 0, gain=100.0)

