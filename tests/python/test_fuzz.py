"""Property-based fuzzing (Hypothesis, seeded, bounded in examples and time) of what a user hands
the library: robot descriptions and gait files with any field replaced by any JSON value, and
bp.simulate's keywords with values of any type. The property each time: the call succeeds with
a usable result, or raises the library's one-line error (bp.Error, ValueError or TypeError) naming
what is wrong; nothing else escapes, nothing crashes."""
import json
from pathlib import Path

import numpy as np
import pytest

import bipedpbc as bp

hypothesis = pytest.importorskip("hypothesis", reason="the fuzz tests need: pip install hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

# Seeded (derandomize) and bounded: the same examples on every run, no database written.
FUZZ = settings(max_examples=400, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])

ROBOT_TEXTS = {name: Path(path).read_text() for name, path in bp.robots().items()}
GAIT_TEXTS = {name: bp.Gait.default(name).to_json() for name in bp.robots()}

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-2**70, 2**70)
    | st.floats(allow_nan=False, allow_infinity=False) | st.sampled_from([0.0, -0.0, 1e-300, 1e300, -1.0])
    | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=6)


def _paths(doc, prefix=()):
    """Every place in a JSON document: (path of keys and indices)."""
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _paths(v, prefix + (i,))


def _replace(doc, path, value):
    if not path:
        return value
    target = doc
    for k in path[:-1]:
        target = target[k]
    target[path[-1]] = value
    return doc


@st.composite
def mutated(draw, texts):
    """A shipped document with one to three places replaced by arbitrary JSON values."""
    name = draw(st.sampled_from(sorted(texts)))
    doc = json.loads(texts[name])
    for _ in range(draw(st.integers(1, 3))):
        places = list(_paths(doc))
        doc = _replace(doc, draw(st.sampled_from(places)), draw(json_values))
    return json.dumps(doc)


def _one_line(e: BaseException) -> None:
    text = str(e)
    assert text and "\n" not in text and "Invoked with" not in text and len(text) < 600, text


@FUZZ
@given(mutated(ROBOT_TEXTS))
def test_robot_descriptions(text):
    try:
        d = bp.RobotDescription.from_json(text)
        model = bp.RobotModel(d)
    except bp.Error as e:
        _one_line(e)
        return
    M = np.asarray(model.mass_matrix(np.full(d.dof, 0.1)))
    assert np.all(np.isfinite(M)) and np.linalg.eigvalsh(M)[0] > 0


@FUZZ
@given(mutated(GAIT_TEXTS))
def test_gait_files(text):
    try:
        gait = _load_gait(text)
    except bp.Error as e:
        _one_line(e)
        return
    assert gait.theta_plus < gait.theta_minus and np.all(np.isfinite(np.asarray(gait.alpha)))


def _load_gait(text):
    return bp.RobotGait.from_json(text) if '"robot"' in text else bp.Gait.from_json(text)


GAIT = bp.Gait.default()
MODEL = bp.Model(GAIT.parameters)
CONTROLLER = bp.make_controller("pd", MODEL, GAIT)
KEYWORDS = ("steps", "control_period", "rtol", "atol", "enforce_friction", "friction", "unilateral_contact",
            "record", "restart_at_samples", "torque_limit", "rate_limit", "motor_time_constant", "mu",
            "encoder_resolution", "noise_std", "noise_seed", "delay_samples", "velocity", "velocity_cutoff",
            "record_every", "simulator", "stream", "plant", "contact")
try:
    import mujoco  # noqa: F401
    SIMULATOR_NAMES = ["rigid", "mujoco"]
except ImportError:  # the mujoco extra is not installed: the rigid plant only
    SIMULATOR_NAMES = ["rigid"]
any_value = (st.none() | st.booleans() | st.integers(-2**70, 2**70) | st.floats()
             | st.sampled_from([0, 1, 2, 1e-3, 0.6, "exact", "filtered", "", "x", *SIMULATOR_NAMES]) | st.text(max_size=4))


@FUZZ
@given(st.dictionaries(st.sampled_from(KEYWORDS), any_value, min_size=1, max_size=3))
def test_simulate_keywords(kwargs):
    kwargs.pop("stream", None)  # files: tested on their own (test_control.py)
    kwargs.setdefault("steps", 1)
    if isinstance(kwargs["steps"], int) and not isinstance(kwargs["steps"], bool) and kwargs["steps"] > 2:
        kwargs["steps"] = 2  # bounded time: the range check is fuzzed below 1
    try:
        r = bp.simulate(CONTROLLER, **kwargs)
    except (TypeError, ValueError) as e:  # bp.Error is a ValueError
        _one_line(e)
        return
    assert r.status in ("completed", "fell", "invalid_impact", "solver_failure"), r.status
    assert r.reason and np.all(np.isfinite(r.t))
