"""No leaks and no invalid memory accesses: leak_check.c (1000 instantiate/free cycles, failure
paths, full runs of two instances with misuse, a fall, reset) under valgrind."""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

import fmpy

HERE = Path(__file__).parent


@pytest.fixture(scope="module")
def driver(tmp_path_factory, vrs):
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    out = tmp_path_factory.mktemp("leak") / "leak_check"
    defines = [f"-DVR_R1={vrs['ida_pbc.R1'][1]}", f"-DVR_TAU3={vrs['tau_disturbance[3]'][1]}",
               f"-DVR_Q1={vrs['q[1]'][1]}", f"-DVR_CONTROLLER={vrs['controller'][1]}"]
    include = Path(fmpy.__file__).parent / "c-code"
    subprocess.run([cc, "-std=c99", "-O1", "-g", "-Wall", "-Werror", f"-I{include}", *defines,
                    str(HERE / "leak_check.c"), "-o", str(out), "-ldl", "-lm"], check=True)
    return out


def run(driver, binary, unzipped, guid, cycles, valgrind=None):
    cmd = [str(driver), str(binary), (unzipped / "resources").as_uri(), guid, str(cycles)]
    if valgrind:
        cmd = [valgrind, "--leak-check=full", "--errors-for-leak-kinds=definite,indirect,possible",
               "--error-exitcode=1", "--quiet", *cmd]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def test_driver_runs(driver, binary, unzipped, model_description):
    r = run(driver, binary, unzipped, model_description.guid, 10)
    assert r.returncode == 0, r.stderr
    assert "leak_check: 10 cycles" in r.stdout


def test_no_leaks_under_valgrind(driver, binary, unzipped, model_description):
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind not installed")
    r = run(driver, binary, unzipped, model_description.guid, 1000, valgrind)
    assert r.returncode == 0, r.stderr[-4000:]
    assert "leak_check: 1000 cycles" in r.stdout
