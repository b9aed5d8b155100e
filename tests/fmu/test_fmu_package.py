"""The packaged FMU: what is in the zip, what fmpy's validator says, and that the binary is
self-contained (no SUNDIALS or other run-time dependency, only the fmi2* API exported)."""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import fmpy
from fmpy.validation import validate_fmu

import bipedpbc
from bipedpbc.fmu import FMU_NAME, fmu_path, write_fmu
from fmu_capi import FUNCTIONS

DATA = Path(bipedpbc.__file__).parent / "data"


def test_validation_finds_no_problem(fmu_file):
    assert validate_fmu(str(fmu_file)) == []
    cli = subprocess.run([sys.executable, "-m", "fmpy", "validate", str(fmu_file)], capture_output=True, text=True)
    assert cli.returncode == 0 and "No problems found" in cli.stdout, cli.stdout + cli.stderr


def test_zip_layout_and_resources(fmu_file):
    with zipfile.ZipFile(fmu_file) as z:
        names = set(z.namelist())
        assert names == {"modelDescription.xml", "binaries/linux64/BipedWalker.so", "resources/rabbit_T0.5_S0.4.json"}
        assert z.read("resources/rabbit_T0.5_S0.4.json") == (DATA / "rabbit_T0.5_S0.4.json").read_bytes()


def test_model_description(model_description, vrs):
    md = model_description
    cs = md.coSimulation
    assert md.fmiVersion == "2.0" and md.modelExchange is None
    assert cs.modelIdentifier == "BipedWalker"
    assert cs.canHandleVariableCommunicationStepSize and not cs.canGetAndSetFMUstate
    assert md.defaultExperiment.stepSize == "0.001"
    for name in ["controller", "ida_pbc.R1", "ida_pbc.R2", "pbc.omega", "io_lin.Kp", "io_lin.Kd",
                 "uncertainty.fraction", "uncertainty.seed", "uncertainty.distribution", "control_period",
                 "velocity_scale", "max_steps", "theta", "lyapunov", "step_count", "last_step_period",
                 "last_step_length", "hip_x", "hip_z", "fallen", "outcome"]:
        assert name in vrs, name
    for base, n in [("q", 5), ("dq", 5), ("u", 4), ("q_offset", 4), ("tau_disturbance", 4)]:
        assert all(f"{base}[{i}]" in vrs for i in range(1, n + 1)), base
    start = {v.name: v.start for v in md.modelVariables}
    assert start["pbc.omega"] == "200" and start["io_lin.Kp"] == "40000" and start["io_lin.Kd"] == "400"
    assert start["control_period"] == "0.001" and start["velocity_scale"] == "0.9"
    assert [float(start[f"q_offset[{i}]"]) for i in range(1, 5)] == [0.02, -0.02, 0.03, 0.05]
    causality = {v.name: v.causality for v in md.modelVariables}
    assert all(causality[f"tau_disturbance[{i}]"] == "input" for i in range(1, 5))
    assert {u.variable.name for u in md.outputs} == {n for n, c in causality.items() if c == "output"}


def test_controller_enumeration_is_the_registry(model_description):
    # Value k is the library's law k - 1 (registry order), named with '_' for '-'.
    controller = next(t for t in model_description.typeDefinitions if t.name == "Controller")
    items = [(item.name, int(item.value)) for item in controller.items]
    assert items == [(name.replace("-", "_"), k + 1) for k, name in enumerate(bipedpbc.CONTROLLERS)]


def test_fmu_path_and_write_fmu(tmp_path):
    assert fmu_path().name == FMU_NAME
    out = write_fmu(tmp_path / "new" / "dir" / "walker.fmu")
    assert out == tmp_path / "new" / "dir" / "walker.fmu"
    assert out.read_bytes() == fmu_path().read_bytes()
    assert write_fmu(tmp_path) == tmp_path / FMU_NAME
    assert fmpy.read_model_description(str(out)).modelName == "BipedWalker"


# ---- runs on a machine without SUNDIALS ------------------------------------------------------

ALLOWED_NEEDED = {"libc.so.6", "libm.so.6", "libstdc++.so.6", "libgcc_s.so.1", "ld-linux-x86-64.so.2"}


def _tool(name):
    path = shutil.which(name)
    if path is None:
        pytest.skip(f"{name} not available")
    return path


def test_needs_only_the_c_and_cxx_runtime(binary):
    dynamic = subprocess.run([_tool("readelf"), "-d", str(binary)], capture_output=True, text=True, check=True).stdout
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[(.+?)\]", dynamic))
    assert needed and needed <= ALLOWED_NEEDED, needed
    ldd = subprocess.run([_tool("ldd"), str(binary)], capture_output=True, text=True, check=True).stdout
    assert "sundials" not in ldd and "not found" not in ldd, ldd


def test_exports_only_the_fmi2_api(binary):
    nm = _tool("nm")
    defined = subprocess.run([nm, "-D", "--defined-only", str(binary)], capture_output=True, text=True,
                             check=True).stdout.split("\n")
    names = [line.split()[-1] for line in defined if line.strip()]
    assert sorted(names) == sorted(FUNCTIONS), sorted(set(names) ^ set(FUNCTIONS))
    undefined = subprocess.run([nm, "-D", "--undefined-only", str(binary)], capture_output=True, text=True,
                               check=True).stdout
    # SUNDIALS (and bipedpbc) are inside: nothing of theirs is left to resolve at load time.
    assert not re.search(r"\b(CVode|N_V|SUN|_ZN8bipedpbc)", undefined), undefined


def test_fmpy_example_script(fmu_file, tmp_path):
    script = Path(__file__).parents[2] / "examples" / "fmpy" / "simulate_walker.py"
    out = tmp_path / "walker.png"
    r = subprocess.run([sys.executable, str(script), "--fmu", str(fmu_file), "--stop-time", "1.2",
                        "--push", "0.8", "0.85", "-20", "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "running at t = 1.200 s after 2 steps" in r.stdout, r.stdout
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
