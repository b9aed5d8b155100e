"""The command line, run as a user runs it (a subprocess of the installed entry point)."""
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bipedpbc as bp

EXE = shutil.which("bipedpbc") or f"{sys.executable} -m bipedpbc"


def run(*args, check=True):
    r = subprocess.run([*EXE.split(), *args], capture_output=True, text=True, timeout=300)
    if check:
        assert r.returncode in (0, 1), r.stderr
    return r


def test_simulate_help_lists_the_registry_and_the_real_robot_flags():
    text = run("simulate", "--help").stdout
    for name in bp.CONTROLLERS:
        assert name in text
    for flag in ("--torque-limit", "--rate-limit", "--motor-time-constant", "--mu", "--encoder-resolution",
                 "--noise-std", "--noise-seed", "--delay-samples", "--velocity", "--velocity-cutoff"):
        assert flag in text, flag
    assert "(default 20)" in text and "(default 0.001)" in text  # the library's defaults


def test_simulate_with_real_robot_conditions_records_them(tmp_path):
    out = tmp_path / "run"
    r = run("simulate", "--controller", "pbc", "--steps", "2", "--torque-limit", "150", "--mu", "0.6",
            "--encoder-resolution", "1e-5", "--delay-samples", "1", "--velocity", "filtered", "--noise-std", "1e-5",
            "--noise-seed", "4", "--no-figures", "--out", str(out))
    summary = json.loads((out / "summary.json").read_text())
    s = summary["settings"]
    assert s["torque_limit"] == 150.0 and s["enforce_friction"] is True and s["friction"] == 0.6
    assert s["encoder_resolution"] == 1e-5 and s["delay_samples"] == 1 and s["velocity"] == "filtered"
    assert s["noise_std"] == 1e-5 and s["noise_seed"] == 4
    assert summary["peak_torque"] <= 150.0
    assert "peak torque" in r.stdout
    u = np.load(out / "trajectory.npz")["u"]
    assert np.abs(u).max() <= 150.0  # the torque that reached the plant
    # the same run from Python gives the same file content
    g = bp.Gait.default()
    m = bp.Model(g.parameters)
    again = bp.simulate(bp.make_controller("pbc", m, g), steps=2, torque_limit=150.0, mu=0.6, encoder_resolution=1e-5,
                        delay_samples=1, velocity="filtered", noise_std=1e-5, noise_seed=4)
    assert again.status == summary["status"] and again.peak_torque == summary["peak_torque"]


@pytest.mark.parametrize("flags, words", [
    (["--delay-samples", "17"], "argument --delay-samples: 17 is not a valid delay: it must be >= 0 and <= 16"),
    (["--torque-limit", "-1"], "argument --torque-limit: -1 is not a valid value: it must be >= 0"),
    (["--steps", "99999999999"], "argument --steps: 99999999999 is not a valid step count"),
    (["--seed", "-3"], "argument --seed: -3 is not a valid seed"),
    (["--control-period", "0", "--encoder-resolution", "1e-4"], "control_period > 0"),
])
def test_simulate_refuses_bad_conditions_in_one_line(tmp_path, flags, words):
    r = run("simulate", *flags, "--no-figures", "--out", str(tmp_path / "x"), check=False)
    assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr


def test_simulate_on_mujoco(tmp_path):
    pytest.importorskip("mujoco", reason="the MuJoCo plant needs: pip install 'bipedpbc[mujoco]'")
    out = tmp_path / "soft"
    run("simulate", "--simulator", "mujoco", "--start", "orbit", "--steps", "2", "--no-figures", "--out", str(out))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["settings"]["simulator"] == "mujoco"
    assert "stance_slip" in summary["steps"][0] and summary["settings"]["contact"]["timestep"] == 2.5e-4


def test_params_writes_a_file_that_loads_back_and_simulate_uses_it(tmp_path):
    path = tmp_path / "robot.json"
    run("params", "--out", str(path))
    p = bp.Parameters.load(path)
    assert p.to_json() == bp.Parameters.rabbit().to_json()
    out = tmp_path / "run"
    run("simulate", "--parameters", str(path), "--controller", "io-lin", "--Kp", "22500", "--Kd", "300", "--steps", "2",
        "--no-figures", "--out", str(out))
    g = bp.Gait.default()
    ref = bp.simulate(bp.make_controller("io-lin", bp.Model(g.parameters), g, Kp=22500.0, Kd=300.0), steps=2)
    assert json.loads((out / "summary.json").read_text())["steps"][-1]["period"] == ref.steps[-1]["period"]


def test_simulate_takes_gains_uncertainty_contact_check_and_start_from_the_command_line(tmp_path):
    out = tmp_path / "run"
    run("simulate", "--rate", "150", "--uncertainty", "0.3", "--distribution", "uniform", "--seed", "5",
        "--no-contact-check", "--q-offset", "0.01", "-0.01", "0.02", "0.03", "--velocity-scale", "0.95", "--steps", "2",
        "--no-figures", "--out", str(out))
    s = json.loads((out / "summary.json").read_text())
    g = bp.Gait.default()
    plant = bp.Model(g.parameters)
    from bipedpbc.studies import uncertain_model
    c = bp.make_controller("ida-pbc", uncertain_model(g.parameters, 0.3, 5, "uniform"), g,
                           **bp.controller_gains("ida-pbc", g, 150.0))
    ref = bp.simulate(c, *bp.off_orbit_state(plant, g, (0.01, -0.01, 0.02, 0.03), 0.95), steps=2,
                      unilateral_contact=False)
    assert s["settings"]["unilateral_contact"] is False
    assert [x["period"] for x in s["steps"]] == [x["period"] for x in ref.steps]
    r = run("simulate", "--R1", "100", "--controller", "pbc", "--out", str(tmp_path / "x"), check=False)
    assert r.returncode == 2 and "pbc has no gain R1; its gains are --Kp, --Kd" in r.stderr


def test_readable_reprs():
    g = bp.Gait.default()
    m = bp.Model(g.parameters)
    assert repr(bp.Parameters.rabbit()).startswith("Parameters(torso=Link(mass=12,")
    assert repr(bp.make_controller("ida-pbc", m, g)) == "IdaPbc(R1=200 I, R2=200 I)"
    assert "T=0.5 s" in repr(g) and "control_period=0.001" in repr(bp.SimulationOptions())
    assert "0x" not in repr(bp.simulate(bp.make_controller("pd", m, g), steps=1))


def test_wrong_python_calls_get_one_line_messages():
    g = bp.Gait.default()
    c = bp.make_controller("ida-pbc", bp.Model(g.parameters), g)
    for kwargs, words in (({"steps": 2.5}, "steps must be an integer, got 2.5"),
                          ({"control_period": "1ms"}, "control_period must be a number"),
                          ({"simulator": "ode"}, "simulator must be one of rigid, mujoco")):
        with pytest.raises((TypeError, ValueError)) as e:
            bp.simulate(c, **kwargs)
        assert words in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(TypeError, match="controller must be a bp.Controller"):
        bp.simulate("ida-pbc")


def test_a_call_pybind11_cannot_match_gets_one_line_naming_what_it_takes():
    m, q = bp.Model.rabbit(), np.zeros(5)
    for call, words in ((lambda: m.forward_dynamics(q, q), "Model.forward_dynamics takes (q, dq, u); it was given "
                                                           "(ndarray, ndarray)"),
                        (lambda: bp.IdaPbc(m), "IdaPbc takes (model, gait, R1, R2); it was given (Model)"),
                        (lambda: bp.Gait.from_json(), "Gait.from_json takes (text); it was given ()"),
                        (lambda: bp.bezier(alpha=3), "bezier takes (alpha, s); it was given (alpha=int)"),
                        (lambda: bp.off_orbit_state(m), "off_orbit_state takes (model, gait, q_offset, "
                                                        "velocity_scale); it was given (Model)")):
        with pytest.raises(TypeError) as e:
            call()
        assert str(e.value) == words
    assert "forward_dynamics(self: bipedpbc._core.Model" in bp.Model.forward_dynamics.__doc__  # help() unchanged


def test_a_type_error_inside_a_python_law_is_not_rewritten():
    """Only pybind11's mismatch for the called function itself is shortened."""
    g = bp.Gait.default()

    class Broken(bp.Controller):
        def torque(self, q, dq):
            return self.model.forward_dynamics(q, dq)  # a wrong call inside: its own message

    with pytest.raises(TypeError, match=r"^Model.forward_dynamics takes \(q, dq, u\)"):
        bp.simulate(Broken(bp.Model(g.parameters), g), steps=1)


@pytest.mark.parametrize("flags, words", [
    (["--period", "0"], "argument --period: 0 is not a valid value: it must be > 0"),
    (["--period", "nan"], "argument --period: nan is not a valid value"),
    (["--length", "-0.5"], "argument --length: -0.5 is not a valid value"),
])
def test_design_gait_refuses_impossible_targets_at_once(flags, words):
    r = run("design-gait", *flags, "--out", "/dev/null", check=False)
    assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr


def test_reproduce_refuses_a_plant_that_does_not_fit_the_gait_at_once(tmp_path):
    params = tmp_path / "short.json"
    d = json.loads(bp.Parameters.rabbit().to_json())
    d["femur"]["length"] = 0.5
    params.write_text(json.dumps(d))
    r = run("reproduce", "--quick", "--parameters", str(params), "--out", str(tmp_path / "r"), check=False)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "do not fit the gait" in r.stderr and not (tmp_path / "r" / "manifest.json").exists()
    assert "--parameters" in run("reproduce", "--help").stdout


def test_export_gait_writes_the_tables_the_firmware_example_holds(tmp_path):
    """examples/embedded/rabbit_gait.h is `export-gait --name rabbit` of the shipped gait: never stale."""
    from pathlib import Path
    out = tmp_path / "t.h"
    r = run("export-gait", "--name", "rabbit", "--out", str(out))
    assert r.returncode == 0 and out.is_file()
    shipped = Path(__file__).resolve().parents[2] / "examples" / "embedded" / "rabbit_gait.h"
    assert out.read_text() == shipped.read_text()
    text = out.read_text()
    assert repr(bp.Gait.default().theta_plus) in text and "rabbit_gains[4][2][16]" in text
    bad = run("export-gait", "--name", "2fast", "--out", str(tmp_path / "x.h"), check=False)
    assert bad.returncode == 2 and "must be a C identifier" in bad.stderr and len(bad.stderr.splitlines()) == 1


def test_robot_flag_takes_a_shipped_name_or_a_description_file(tmp_path):
    by_name = json.loads(run("info", "--robot", "rabbit").stdout)
    assert by_name == json.loads(run("info").stdout)
    # A five-link description with a heavier torso walks as that plant.
    doc = json.loads(Path(bp.robots()["rabbit"]).read_text(encoding="utf-8"))
    doc["torso"]["mass"] = 13.0
    robot = tmp_path / "heavy.json"
    robot.write_text(json.dumps(doc))
    assert json.loads(run("info", "--robot", str(robot)).stdout)["total_mass_kg"] == 33.0
    out = tmp_path / "run"
    run("simulate", "--robot", str(robot), "--steps", "2", "--no-figures", "--out", str(out))
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"


def test_robot_and_gait_that_disagree_are_refused_by_name(tmp_path):
    """--robot names the plant: one of another size than the gait's robot is refused, never
    silently replaced by the gait's own robot."""
    seven = tmp_path / "seven.json"
    bp.Gait.default("seven_link").save(seven)
    heavy = json.loads(Path(bp.robots()["rabbit"]).read_text())
    heavy["torso"]["mass"] = 60.0
    (tmp_path / "heavy.json").write_text(json.dumps(heavy))
    for robot in ("rabbit", str(tmp_path / "heavy.json"), "three_link"):
        for command in ("simulate", "reproduce"):
            r = run(command, "--robot", robot, "--gait", str(seven), "--out", str(tmp_path / "o"), check=False)
            assert r.returncode == 2 and f"--robot {robot}" in r.stderr and "does not fit --gait" in r.stderr, r.stderr
            assert "links" in r.stderr and not (tmp_path / "o").exists()


def test_robot_flag_refuses_what_it_cannot_run(tmp_path):
    r = run("draw", "--robot", "seven_link", "--out", str(tmp_path / "x.png"), check=False)
    assert r.returncode == 2 and "robot 'seven_link' has 7 links: draw runs five-link robots only" in r.stderr
    r = run("simulate", "--robot", "three_link", "--uncertainty", "0.2", "--out", str(tmp_path / "u"), check=False)
    assert r.returncode == 2 and "--uncertainty: run RABBIT's five-link model only" in r.stderr
    r = run("simulate", "--robot", "three_link", "--torque-limit", "150", "--out", str(tmp_path / "t"), check=False)
    assert r.returncode == 2 and "torque_limit not available for three_link" in r.stderr
    r = run("design-gait", "--robot", "cassie", check=False)
    assert r.returncode == 2 and "unknown robot 'cassie'" in r.stderr
    r = run("info", "--robot", "rabbit", "--parameters", "p.json", check=False)
    assert r.returncode == 2 and "not allowed with argument" in r.stderr


def test_design_gait_takes_the_robot_files_limits(monkeypatch):
    from bipedpbc import cli, gait_design
    seen = {}

    def fake_design(model, spec, max_iter):
        seen["spec"] = spec
        raise gait_design.GaitDesignError("stopped by the test")

    monkeypatch.setattr(gait_design, "design_gait", fake_design)
    doc = json.loads(Path(bp.robots()["rabbit"]).read_text(encoding="utf-8"))
    for leg in ("stance", "swing"):
        doc["legs"][leg][1]["torque_limit"] = 80.0
    doc["friction"] = 0.5
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        robot = Path(d) / "weak.json"
        robot.write_text(json.dumps(doc))
        assert cli.main(["design-gait", "--robot", str(robot), "--out", str(Path(d) / "g.json")]) == 1
        assert seen["spec"].max_torque == 80.0 and seen["spec"].friction == 0.5
        assert cli.main(["design-gait", "--robot", str(robot), "--max-torque", "120", "--out", "x"]) == 1
        assert seen["spec"].max_torque == 120.0


@pytest.mark.parametrize("robot", ["three_link", "seven_link"])
def test_simulate_and_reproduce_walk_other_robots(tmp_path, robot):
    out = tmp_path / "walk"
    r = run("simulate", "--robot", robot, "--controller", "io-lin", "--steps", "3", "--out", str(out))
    assert "io-lin: completed; 3 steps" in r.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["settings"]["robot"] == robot
    assert (out / "walk.png").stat().st_size > 0
    rep = tmp_path / "rep"
    run("reproduce", "--robot", robot, "--out", str(rep))
    text = (rep / "report.md").read_text()
    assert f"# bipedpbc on {robot}" in text and "design checks: all pass" in text
    assert json.loads((rep / "manifest.json").read_text())["command"] == "reproduce"
    assert (rep / "walking.gif").stat().st_size > 0 and "(walking.gif)" in text
    rows = json.loads((rep / "summary.json").read_text())["case_study_1"]
    assert all(rows[f"{c}|hold_1ms"]["status"] == "completed" for c in ("ida-pbc", "pbc", "io-lin"))


def test_design_gait_for_another_robot_takes_each_joints_limit(monkeypatch):
    from bipedpbc import cli, gait_design
    seen = {}

    def fake_design(model, spec, max_iter):
        seen["model"], seen["spec"] = model, spec
        raise gait_design.GaitDesignError("stopped by the test")

    monkeypatch.setattr(gait_design, "design_gait", fake_design)
    assert cli.main(["design-gait", "--robot", "seven_link", "--max-delta2", "0.7", "--out", "x"]) == 1
    assert isinstance(seen["model"], bp.RobotModel) and seen["model"].dof == 7
    assert seen["spec"].torque_limits == (150.0, 150.0, 150.0, 150.0, 50.0, 50.0) and seen["spec"].max_delta2 == 0.7
    assert cli.main(["design-gait", "--robot", "seven_link", "--max-torque", "90", "--out", "x"]) == 1
    assert seen["spec"].torque_limits is None and seen["spec"].max_torque == 90.0

