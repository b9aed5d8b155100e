"""The embedded core on a microcontroller: the firmware of examples/embedded cross-built for a
Cortex-M7 (double-precision FPU) with Debian's gcc-arm-none-eabi and run on QEMU's MPS2 AN500
board: its torques at 100 recorded closed-loop states against the host library's, every law;
no heap, exception or RTTI symbol in the images; the 1 kHz loop example runs. tools/setup.sh
installs the toolchain and QEMU."""
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bipedpbc as bp

ROOT = Path(__file__).resolve().parents[2]
EMBEDDED = ROOT / "examples" / "embedded"
TOOLS = ("arm-none-eabi-gcc", "arm-none-eabi-nm", "arm-none-eabi-size", "qemu-system-arm")
QEMU = ["qemu-system-arm", "-M", "mps2-an500", "-nographic", "-monitor", "none", "-serial", "none",
        "-semihosting-config", "enable=on,target=native", "-icount", "shift=0,align=off,sleep=off", "-kernel"]
STATES = 100


def cmake() -> str:
    return shutil.which("cmake", path=str(Path(sys.executable).parent)) or shutil.which("cmake") or "cmake"


def recorded_states() -> np.ndarray:
    """100 states of a 2-step IDA-PBC walk from the case-study start (off the orbit, then on it)."""
    g = bp.Gait.default()
    r = bp.simulate(bp.make_controller("ida-pbc", bp.Model(g.parameters), g), steps=2)
    pick = np.linspace(0, len(r.t) - 1, STATES).round().astype(int)
    return np.hstack([r.q[pick], r.dq[pick]])


@pytest.fixture(scope="module")
def firmware(tmp_path_factory):
    missing = [t for t in TOOLS if not shutil.which(t)]
    if missing:
        pytest.fail(f"the embedded test needs {', '.join(missing)}: run bash tools/setup.sh")
    work = tmp_path_factory.mktemp("arm")
    states = recorded_states()
    rows = ",\n".join("  {" + ", ".join(float(v).hex() for v in x) + "}" for x in states)
    (work / "states.h").write_text(f"enum {{ kStateCount = {STATES} }};\n"
                                   f"static const double kStates[{STATES}][10] = {{\n{rows}}};\n")
    build = work / "build"
    subprocess.run([cmake(), "-S", str(EMBEDDED), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
                    f"-DCMAKE_TOOLCHAIN_FILE={EMBEDDED / 'arm-none-eabi.cmake'}", f"-DBIPEDPBC_STATES_DIR={work}"],
                   check=True, capture_output=True)
    r = subprocess.run([cmake(), "--build", str(build), "-j2"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return build, states


def run_qemu(elf: Path) -> str:
    r = subprocess.run(QEMU + [str(elf)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, f"{elf.name} exited with {r.returncode}: {r.stdout[-500:]}{r.stderr[-500:]}"
    return r.stderr  # QEMU writes the semihosting console to its stderr


def doubles(fields) -> np.ndarray:
    return np.array([np.frombuffer(bytes.fromhex(f)[::-1], dtype="<f8")[0] for f in fields])


def test_the_cortex_m7_computes_the_host_librarys_torques(firmware):
    build, states = firmware
    out = run_qemu(build / "replay.elf")
    assert out.rstrip().endswith("END")
    g = bp.Gait.default()
    model = bp.Model(g.parameters)
    worst = {}
    for k, law in enumerate(bp.CONTROLLERS):
        arm = np.array([doubles(line.split()[1:]) for line in out.splitlines() if line.startswith(f"U{k} ")])
        assert arm.shape == (STATES, 4), law
        c = bp.make_controller(law, model, g)
        host = np.array([c.compute(x[:5], x[5:]).u for x in states])
        size = np.maximum(1.0, np.abs(host).max(axis=1))
        rel = np.abs(arm - host).max(axis=1) / size  # relative to the torque vector's size
        # Both sides run the core's own sin, cos and atan2 (bipedpbc/math.hpp) with IEEE arithmetic
        # and no fused multiply-add; what remains is the order of Eigen's sums (SSE2 on the host).
        assert np.all(rel <= 1e-12), f"{law}: {rel.max():.3g} at state {rel.argmax()}"
        worst[law] = (rel.max(), np.mean(np.all(arm == host, axis=1)))
    for law, (big, same) in worst.items():
        print(f"{law}: ARM against host, largest relative difference {big:.3g}; {100 * same:.0f} % of states bit for bit")


def test_instruction_count_per_control_step_is_measured(firmware):
    build, _ = firmware
    out = run_qemu(build / "replay.elf")
    ticks, known = doubles(next(line for line in out.splitlines() if line.startswith("C ")).split()[1:])
    per_tick = known / ticks  # instructions per SysTick count under -icount shift=0 (40 at 25 MHz)
    assert 30 < per_tick < 50
    for k, law in enumerate(bp.CONTROLLERS):
        counts = doubles(next(line for line in out.splitlines() if line.startswith(f"T{k} ")).split()[1:])[0]
        per_step = counts * per_tick / STATES
        assert 500 < per_step < 200_000, law
        print(f"{law}: {per_step:.0f} instructions per control step on the Cortex-M7 (QEMU icount)")


def test_the_images_have_no_heap_exception_or_rtti_symbol(firmware):
    build, _ = firmware
    files = [build / "walker_loop.elf", build / "replay.elf", build / "bipedpbc" / "libbipedpbc_control.a"]
    r = subprocess.run([cmake(), "-DNM=arm-none-eabi-nm", "-DFILES=" + ";".join(map(str, files)), "-P",
                        str(ROOT / "tests" / "cpp" / "check_control_symbols.cmake")], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    size = subprocess.run(["arm-none-eabi-size", str(build / "walker_loop.elf")], capture_output=True, text=True)
    text, data, bss = map(int, size.stdout.splitlines()[1].split()[:3])
    assert text < 256 * 1024 and data + bss < 16 * 1024  # a small MCU's flash and RAM
    print(f"walker_loop.elf: flash {text + data} B, RAM {data + bss} B (+ 64 KiB stack reserved)")


def test_the_1khz_loop_example_runs(firmware):
    build, _ = firmware
    out = run_qemu(build / "walker_loop.elf")
    assert "200 control steps at 1 kHz" in out
    u = doubles(re.search(r"^U (.*)$", out, re.M).group(1).split())
    g = bp.Gait.default()
    host = bp.make_controller("ida-pbc", bp.Model(g.parameters), g).compute(
        np.array([0.45, 0.15, 0.3, 0.4, 0.05]), np.array([0.2, -1.0, 0.1, 0.5, 0.8])).u
    np.testing.assert_allclose(u, host, rtol=1e-12)
