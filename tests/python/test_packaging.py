"""What the README promises a C++ consumer after tools/setup.sh: find_package(bipedpbc) from the
venv's prefix builds and runs examples/cpp."""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PREFIX = Path(sys.prefix)


@pytest.mark.skipif(not (PREFIX / "lib" / "cmake" / "bipedpbc" / "bipedpbcConfig.cmake").is_file(),
                    reason="the C++ package is not installed in this environment's prefix (tools/setup.sh does it)")
def test_the_cpp_example_builds_against_the_venv(tmp_path):
    cmake = shutil.which("cmake", path=str(PREFIX / "bin")) or "cmake"
    build = tmp_path / "example"
    for cmd in ([cmake, "-S", str(ROOT / "examples" / "cpp"), "-B", str(build), f"-DCMAKE_PREFIX_PATH={PREFIX}"],
                [cmake, "--build", str(build)]):
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stdout + r.stderr
    run = subprocess.run([str(build / "bipedpbc_example")], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and run.stdout, run.stderr
