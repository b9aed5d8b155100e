"""Set-up shared by the Python tests: the RABBIT model and its SymPy reference, the shipped gait,
the case studies' off-orbit start, controllers by name, a second parameter set and the bad
arguments of the bindings. Objects are built once per test module (a module may change its
own); the factories make a new object at every call."""
import numpy as np
import pytest

import bipedpbc as bp
import reference_model as rm


@pytest.fixture(scope="module")
def model():
    """The C++ model of RABBIT, the robot the shipped gait was designed for."""
    return bp.Model.rabbit()


@pytest.fixture(scope="module")
def gait():
    """The shipped gait (T = 0.5 s, S = 0.4 m)."""
    return bp.Gait.default()


@pytest.fixture(scope="module")
def ref():
    """The independent SymPy reference of RABBIT."""
    return rm.Reference()


@pytest.fixture(scope="module")
def start(model, gait):
    """The documented off-orbit initial state of the case studies."""
    return bp.off_orbit_state(model, gait)


@pytest.fixture(scope="module")
def controller(model, gait):
    """controller(name, **gains): bp.make_controller on the nominal model and the shipped gait."""
    return lambda name, **gains: bp.make_controller(name, model, gait, **gains)


@pytest.fixture(scope="session")
def other_parameters():
    """other_parameters(): a new copy, at every call, of a non-RABBIT set. Femur and tibia differ
    in every field (so swapped fields show up) and in length (so theta(q) is not linear in q3 and
    the manifold's curvature terms are non-zero)."""
    def make():
        p = bp.Parameters()
        p.torso = bp.Link(10.5, 0.7, 0.31, 1.1)
        p.femur = bp.Link(5.9, 0.43, 0.16, 0.36)
        p.tibia = bp.Link(2.7, 0.37, 0.19, 0.13)
        p.gravity = 9.7
        return p
    return make


@pytest.fixture(scope="session")
def bad_values():
    """bad_values(n): {what: value} of arguments a binding must refuse where it takes n numbers."""
    def values(n):
        nan, inf = np.ones(n), np.ones(n)
        nan[1], inf[-1] = np.nan, -np.inf
        return {"short": np.ones(n - 1), "long": np.ones(n + 1), "column": np.ones((n, 1)),
                "scalar": 1.0, "text": "abc", "nan": nan, "inf": inf}
    return values


@pytest.fixture(scope="session")
def in_threads():
    """in_threads(f, n): f() run by n threads at once, their results in a list."""
    import threading

    def run(f, n):
        results = [None] * n
        threads = [threading.Thread(target=lambda i=i: results.__setitem__(i, f())) for i in range(n)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        return results
    return run


@pytest.fixture(scope="session")
def interrupted_run():
    """interrupted_run(f, seconds): f() interrupted by Ctrl-C (as the main thread gets it) after
    `seconds`; asserts it raised bp.Interrupted with a whole partial result, and returns that."""
    import _thread
    import threading

    def run(f, seconds):
        import signal
        # Ctrl-C as in a terminal, also where this run ignores SIGINT (a background job).
        previous = signal.signal(signal.SIGINT, signal.default_int_handler)
        timer = threading.Timer(seconds, _thread.interrupt_main)
        timer.start()
        try:
            with pytest.raises(bp.Interrupted) as caught:
                f()
        finally:
            timer.join()
            signal.signal(signal.SIGINT, previous)
        r = caught.value.result
        assert isinstance(caught.value, KeyboardInterrupt)  # a loop of runs still stops
        assert r.status == "interrupted" and "Ctrl-C" in r.reason
        assert 0 < len(r.t) == len(r.q) == len(r.dq) == len(r.u) == len(r.lyapunov) == len(r.step)
        assert np.all(np.diff(r.t) >= 0) and np.all(np.isfinite(r.q)) and len(r.steps) == r.step[-1]
        assert r.summary()["status"] == "interrupted"
        return r
    return run
