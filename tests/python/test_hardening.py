"""Hostile input and interruptions (each was a crash, a traceback or a silent wrong result):
untrusted files, concurrent use, writes that fail halfway, Ctrl-C, and a bounded fuzz of the
file readers."""
import json
import os
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import bipedpbc as bp

GAIT_TEXT = bp.Gait.default().to_json()
EXE = [sys.executable, "-m", "bipedpbc"]


def gait_with(**changes) -> str:
    d = json.loads(GAIT_TEXT)
    d.update(changes)
    return json.dumps(d)


# ---- untrusted files -------------------------------------------------------------------------

def test_deep_nesting_is_refused_not_a_crash(tmp_path):
    deep = GAIT_TEXT.replace('"design": {', '"design": {"x": ' + "[" * 100000 + "]" * 100000 + ", ", 1)
    with pytest.raises(bp.Error, match="nests deeper than 64 levels"):
        bp.Gait.from_json(deep)
    path = tmp_path / "deep.json"
    path.write_text(deep)
    with pytest.raises(bp.Error, match="deep.json.*nests deeper"):
        bp.Gait.load(path)
    r = subprocess.run(EXE + ["simulate", "--gait", str(path), "--out", str(tmp_path / "o")], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2 and "nests deeper" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize("text, words", [
    (gait_with(format=5), '"format" must be "bipedpbc-gait"'),
    (GAIT_TEXT.replace('"period": 0.5', '"period": 1e400', 1), "not valid JSON"),
    (gait_with(description=5), '"description" must be a string'),
    (gait_with(version=4294967297), 'unsupported "version"'),
    (GAIT_TEXT.replace('"period":', '"period": 1, "period":', 1), 'duplicate key "period"'),
    ('{"format": "bipedpbc-gait",\n "version": 1,\n "alpha": [1, 2,,]}', "line 3, column"),
    (gait_with(parameters=[1, 2]), '"parameters" (the robot model) must be an object'),
])
def test_bad_gait_files_are_errors_that_say_what_is_wrong(text, words):
    with pytest.raises(bp.Error) as e:
        bp.Gait.from_json(text)
    assert words in str(e.value) and "json.exception" not in str(e.value)


def test_unreadable_files_name_the_file(tmp_path):
    latin = tmp_path / "latin.json"
    latin.write_bytes(GAIT_TEXT.replace("RABBIT", "RABBIT \xe9").encode("latin-1"))
    with pytest.raises(bp.Error, match="latin.json"):
        bp.Gait.load(latin)
    utf16 = tmp_path / "utf16.json"
    utf16.write_text(GAIT_TEXT, encoding="utf-16")
    with pytest.raises(bp.Error, match="UTF-16"):
        bp.Gait.load(utf16)
    with pytest.raises(bp.Error, match="is a directory"):
        bp.Gait.load(tmp_path)
    with pytest.raises(bp.Error, match="NUL byte"):
        bp.Gait.load(str(tmp_path / "a\0b.json"))
    with pytest.raises(bp.Error, match="cannot open"):
        bp.Parameters.load(tmp_path / "missing.json")


def test_implausible_parameters_are_refused():
    p = json.loads(bp.Parameters.rabbit().to_json())
    p["rotor"] = {"inertia": 1.0, "gear_ratio": 1e200}
    with pytest.raises(bp.Error, match="reflected inertia"):
        bp.Parameters.from_json(json.dumps(p))
    with pytest.raises(bp.Error, match="panels must be 1 to 100000"):
        bp.ZeroDynamics(bp.Model.rabbit(), bp.Gait.default(), 2 ** 31 - 1)


def test_simulator_refuses_a_gait_that_does_not_fit_the_plant(model, gait):
    longer = bp.Parameters.rabbit()
    longer.tibia.length = 0.45
    with pytest.raises(bp.Error, match="the gait does not fit the plant"):
        bp.Simulator(bp.Model(longer), bp.make_controller("ida-pbc", model, gait))
    with pytest.raises(bp.Error, match="steps must be 1 to 100000"):
        bp.simulate(bp.make_controller("ida-pbc", model, gait), steps=100001)
    with pytest.raises(bp.Error, match="GB; ask for fewer steps or record = false"):
        bp.simulate(bp.make_controller("ida-pbc", model, gait), steps=100000)


def test_bounded_fuzz_of_the_readers():
    rng = random.Random(1)
    texts = [GAIT_TEXT, bp.Parameters.rabbit().to_json()]
    readers = [bp.Gait.from_json, bp.Parameters.from_json]
    for i in range(400):
        k = i % 2
        b = bytearray(texts[k].encode())
        for _ in range(rng.randint(1, 4)):
            pos = rng.randrange(len(b))
            op = rng.random()
            if op < 0.4:
                b[pos] = rng.randrange(256)
            elif op < 0.7:
                del b[pos]
            else:
                b.insert(pos, rng.choice(b'{}[]",:0e-.9 \xff'))
        try:
            readers[k](bytes(b))
        except bp.Error:
            pass  # the only acceptable failure: a message naming what is wrong


# ---- writes that fail, and run directories ---------------------------------------------------

def test_saves_that_fail_raise_and_keep_the_old_file(tmp_path):
    with pytest.raises(bp.Error, match="No space left on device"):
        bp.Gait.default().save("/dev/full")
    with pytest.raises(bp.Error, match="No space left"):
        bp.Parameters.rabbit().save("/dev/full")
    target = tmp_path / "gait.json"
    bp.Gait.default().save(target)
    before = target.read_bytes()
    blocker = tmp_path / f"gait.json.tmp{os.getpid()}"  # the temporary's name, taken: the write fails
    blocker.mkdir()
    with pytest.raises(bp.Error, match="cannot write gait file"):
        bp.Gait.default().save(target)
    assert target.read_bytes() == before  # whole, the old content


def test_run_directories_carry_a_manifest_written_last(tmp_path, model, gait):
    out = tmp_path / "run"
    r = bp.simulate(bp.make_controller("ida-pbc", model, gait), steps=1)
    r.save(out)
    m = json.loads((out / "manifest.json").read_text())
    assert m["complete"] and m["files"] == ["summary.json", "trajectory.npz"] and m["command"] == "simulate"
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporaries left


def test_simulate_manifest_lists_the_figures_and_is_not_written_after_an_interrupt(tmp_path, monkeypatch):
    from bipedpbc import cli, plots

    out = tmp_path / "run"
    assert cli.main(["simulate", "--steps", "1", "--out", str(out)]) == 0
    listed = json.loads((out / "manifest.json").read_text())["files"]
    assert listed == sorted(p.name for p in out.iterdir() if p.name != "manifest.json")
    assert any(f.endswith(".png") for f in listed) and "summary.json" in listed

    def interrupted(*args, **kwargs):  # Ctrl-C while the figures are drawn
        raise KeyboardInterrupt

    monkeypatch.setattr(plots, "case_study_figures", interrupted)
    assert cli.main(["simulate", "--steps", "1", "--out", str(out)]) == 130
    assert not (out / "manifest.json").exists()  # the folder says it is incomplete


def test_every_written_json_is_strict(tmp_path, model, gait):
    out = tmp_path / "run"
    bp.simulate(bp.make_controller("ida-pbc", model, gait), steps=1).save(out)
    for f in out.glob("*.json"):
        json.loads(f.read_text(), parse_constant=lambda c: pytest.fail(f"{f.name} holds {c}"))


# ---- concurrency ------------------------------------------------------------------------------

def test_a_simulator_refuses_a_second_thread(model, gait):
    sim = bp.Simulator(model, bp.make_controller("ida-pbc", model, gait))
    sim.reset(*bp.off_orbit_state(model, gait))
    errors = []
    worker = threading.Thread(target=lambda: sim.advance_to(8.0))
    worker.start()
    time.sleep(0.005)
    for call in (lambda: sim.steps, lambda: sim.reset(*bp.orbit_state(model, gait)), lambda: sim.trajectory()):
        try:
            call()
        except RuntimeError as e:
            errors.append(str(e))
    worker.join()
    assert errors and all("in use by another thread" in e for e in errors)
    assert sim.steps_completed > 0  # and it is usable again afterwards


def test_one_controller_shared_by_four_threads_gives_the_serial_results(model, gait, in_threads):
    c = bp.make_controller("ida-pbc", model, gait)
    serial = bp.simulate(c, steps=2)
    for r in in_threads(lambda: bp.simulate(c, steps=2), 4):
        np.testing.assert_array_equal(r.q, serial.q)
        np.testing.assert_array_equal(r.lyapunov, serial.lyapunov)


# ---- Ctrl-C -----------------------------------------------------------------------------------

def test_ctrl_c_inside_a_simulation_stops_at_once_with_one_line(tmp_path):
    # The child gets Ctrl-C's default action even where this run ignores SIGINT (a background job):
    # Python then installs its KeyboardInterrupt handler, as in a terminal.
    with subprocess.Popen(EXE + ["simulate", "--steps", "4000", "--no-figures", "--out", str(tmp_path / "o")],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL)) as p:
        try:
            assert p.stdout.readline().startswith("simulating ida-pbc, 4000 steps")  # printed just before the run
            time.sleep(0.3)  # inside the C++ integration, which takes seconds for 4000 steps
            sent = time.perf_counter()
            p.send_signal(signal.SIGINT)
            _, err = p.communicate(timeout=60)
        finally:
            p.kill()
    assert time.perf_counter() - sent < 1.0
    lines = err.strip().splitlines()
    assert p.returncode == 130 and len(lines) == 1 and lines[0].startswith("bipedpbc simulate: interrupted at t = ")
    assert not (tmp_path / "o" / "manifest.json").exists()


def test_ctrl_c_in_simulate_raises_interrupted_with_the_run_so_far(model, gait, interrupted_run):
    r = interrupted_run(lambda: bp.simulate(bp.make_controller("ida-pbc", model, gait), steps=4000), 0.3)
    assert r.t[-1] > 0.01  # it ran, and stopped long before 4000 steps


@pytest.mark.parametrize("keyword, value, words", [
    ("noise_seed", -1, "noise_seed must be 0 to"), ("steps", 2**31, "steps must be 1 to"),
    ("steps", 0, "steps must be 1 to"), ("delay_samples", 2**63, "delay_samples must be 0 to"),
    ("record_every", 0, "record_every must be 1 to"), ("mu", "1", "mu must be a positive number"),
    ("mu", float("nan"), "mu must be a positive number"), ("mu", -0.5, "mu must be a positive number"),
    ("velocity", None, "velocity must be one of exact, difference, filtered"),
    ("velocity", "observer?", "velocity must be one of"), ("record", "yes", "record must be True or False"),
    ("unilateral_contact", None, "unilateral_contact must be True or False"),
    ("enforce_friction", 1, "enforce_friction must be True or False"),
    ("restart_at_samples", "no", "restart_at_samples must be True or False"),
    ("plant", "x", "plant must be a bp.Model"), ("contact", "x", "contact must be a bipedpbc.mujoco_plant"),
])
def test_simulate_keywords_out_of_range_are_one_line_errors(model, gait, keyword, value, words):
    """What pybind11 would answer with its signature list, or silently take (None as False), is
    one line naming the keyword."""
    c = bp.make_controller("pd", model, gait)
    with pytest.raises((TypeError, ValueError)) as e:
        bp.simulate(c, **{"steps": 2, keyword: value})
    text = str(e.value)
    assert words in text and "\n" not in text and "Invoked with" not in text, text


def test_advance_to_refuses_a_time_that_is_not_a_number(model, gait):
    sim = bp.Simulator(model, bp.make_controller("pd", model, gait), bp.SimulationOptions())
    sim.reset(*bp.orbit_state(model, gait))
    for t in (float("nan"), float("inf"), -float("inf")):
        with pytest.raises(ValueError, match="advance_to: t must be a finite time"):
            sim.advance_to(t)
    assert sim.advance_to(0.01).name == "running" and sim.time == pytest.approx(0.01)


def _description(robot="three_link", **edit):
    d = json.loads(Path(bp.robots()[robot]).read_text())
    for path, value in edit.items():
        *keys, last = path.split("__")
        target = d
        for k in keys:
            target = target[int(k)] if k.isdigit() else target[k]
        target[int(last) if last.isdigit() else last] = value
    return d


@pytest.mark.parametrize("edit, words", [
    (dict(torso__mass=1e300), "torso.mass = 1e+300 is invalid: must be a positive number (kg), at most 1e4"),
    (dict(legs__stance__0__length=1e300, legs__swing__0__length=1e300), "length = 1e+300 is invalid"),
    (dict(torso__inertia=1e9), "torso.inertia = 1e+09 is invalid"),
    (dict(gravity=1e5), "gravity = 100000 is invalid"),
    (dict(name="three\nlink"), "robot name \"three\\x0alink\" holds a control or non-ASCII character"),
    (dict(legs__stance__0__joint="hip\x00"), "holds a control or non-ASCII character"),
    (dict(actuated=["stance_hip", "swing_hip", "swing_hip"]), "actuated lists \"swing_hip\" twice"),
    (dict(legs__stance__0__com=0.0, legs__swing__0__com=0.0), "the mass matrix is singular"),
])
def test_descriptions_out_of_their_range_are_refused_by_field(tmp_path, edit, words):
    path = tmp_path / "robot.json"
    path.write_text(json.dumps(_description(**edit)))
    with pytest.raises(bp.Error) as e:
        bp.Model.from_file(path)
    assert words in str(e.value) and "\n" not in str(e.value), str(e.value)
    assert len(str(e.value)) < 400


def test_readers_refuse_an_endless_or_huge_file(tmp_path):
    with pytest.raises(bp.Error, match="larger than 16 MiB"):
        bp.RobotDescription.load("/dev/zero")
    big = tmp_path / "big.json"
    big.write_bytes(b" " * (17 << 20))
    with pytest.raises(bp.Error, match="big.json.*larger than 16 MiB"):
        bp.Gait.load(big)


def test_parameters_out_of_their_range_are_refused():
    p = bp.Parameters.rabbit()
    p.torso.mass = 1e300
    with pytest.raises(bp.Error, match="torso.mass = 1e\\+300 is invalid"):
        bp.Model(p)
    # Not singular: a femur with its CoM at the hip and no inertia still carries the tibia round.
    p = bp.Parameters.rabbit()
    p.femur.com, p.femur.inertia = 0.0, 0.0
    assert np.linalg.eigvalsh(bp.Model(p).mass_matrix(np.zeros(5)))[0] > 0


def test_robot_named_like_a_shipped_one_with_other_links_is_told_so(tmp_path):
    d = _description(name="rabbit")
    (tmp_path / "r.json").write_text(json.dumps(d))
    r = subprocess.run([sys.executable, "-m", "bipedpbc", "simulate", "--robot", str(tmp_path / "r.json"),
                        "--steps", "1", "--no-figures", "--out", str(tmp_path / "o")], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 2 and "robot 'rabbit' has 3 links, but the shipped rabbit has 5" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


def test_design_gait_without_gravity_is_one_line(tmp_path):
    d = _description(gravity=0.0)
    (tmp_path / "g0.json").write_text(json.dumps(d))
    r = subprocess.run([sys.executable, "-m", "bipedpbc", "design-gait", "--robot", str(tmp_path / "g0.json"),
                        "--out", str(tmp_path / "gait.json")], capture_output=True, text=True, timeout=300)
    assert r.returncode != 0 and "gravity = 0: a walking gait needs gravity > 0" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "gait.json").exists()


@pytest.mark.parametrize("simulator", ["rigid", "mujoco"])
def test_ctrl_c_in_a_python_laws_first_torque_is_an_interrupt_with_its_result(model, gait, simulator):
    """Ctrl-C can land in the first torque() of a Python law (the start's control instant)."""
    if simulator == "mujoco":
        pytest.importorskip("mujoco")

    class Interrupted(bp.Controller):
        def __init__(self):
            super().__init__(model, gait, "interrupted")

        def torque(self, q, dq):
            raise KeyboardInterrupt

    with pytest.raises(bp.Interrupted) as e:
        bp.simulate(Interrupted(), steps=1, simulator=simulator)
    assert e.value.result.status == "interrupted" and "Ctrl-C" in e.value.result.reason


@pytest.mark.parametrize("attr, value, words", [
    ("steps", 2**31, "SimulationOptions.steps must be an int that its C++ field holds, got 2147483648"),
    ("steps", "x", "SimulationOptions.steps must be an int, got 'x'"),
    ("rtol", "a", "SimulationOptions.rtol must be a float, got 'a'"),
    ("unilateral_contact", None, "SimulationOptions.unilateral_contact must be True or False, got None"),
    ("record", 1, "SimulationOptions.record must be True or False, got 1"),
])
def test_setters_refuse_wrong_values_in_one_line(attr, value, words):
    o = bp.SimulationOptions()
    with pytest.raises(TypeError) as e:
        setattr(o, attr, value)
    assert str(e.value) == words
    o.unilateral_contact = np.bool_(False)
    assert o.unilateral_contact is False
