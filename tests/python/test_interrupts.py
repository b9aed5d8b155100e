"""Ctrl-C at every stage of `bipedpbc reproduce --quick`, sent as a user's terminal would (SIGINT
to the command): while the library imports, in the serial case studies, while the Dask cluster
starts, while it runs the studies, after it closed. Each time: exit code 130, one line on
stderr that says so, no traceback, and no manifest (the folder says it is incomplete).

    python tests/python/test_interrupts.py --tries 100   # timed tries at random stages and offsets
"""
from __future__ import annotations

import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

# The installed command beside this interpreter (its launcher guards the imports too).
EXE = next((str(p) for p in (Path(sys.executable).parent / "bipedpbc",) if p.exists()), shutil.which("bipedpbc"))

# (what the interrupt lands in, the stage line to wait for, seconds after it). IMPORTS: once numpy's
# core is mapped into the process (/proc/PID/maps), i.e. while bipedpbc.cli imports its libraries.
IMPORTS = "imports"
STAGES = [
    ("imports", IMPORTS, 0.0),
    ("case study I", "[2/8]", 0.3),
    ("the Dask cluster starting", "[4/8]", 0.05),
    ("the real-robot study on the cluster", "[5/8]", 0.3),
    ("the MuJoCo study on the cluster", "[6/8]", 1.0),
    ("the animation, after the cluster closed", "[7/8]", 0.3),
]


def interrupt(out: Path, marker: str | None, delay: float) -> tuple[int, str]:
    """Runs reproduce --quick into `out`, sends SIGINT `delay` s after the line starting with
    `marker` (IMPORTS: after the imports began); returns the exit code and stderr."""
    import tempfile
    import threading

    env = dict(os.environ, PYTHONUNBUFFERED="1")
    errors = tempfile.TemporaryFile("w+")  # a file, not a pipe: the run's progress bars never block it
    p = subprocess.Popen([EXE, "reproduce", "--quick", "--out", str(out)], stdout=subprocess.PIPE,
                         stderr=errors, text=True, env=env)
    watchdog = threading.Timer(300, p.kill)  # a stage that never comes ends the try, not the suite
    watchdog.start()
    try:
        if marker is IMPORTS:
            maps = Path(f"/proc/{p.pid}/maps")
            try:
                while p.poll() is None and "_multiarray_umath" not in maps.read_text():
                    time.sleep(0.002)
            except OSError:  # the process ended while its map was read
                pass
        else:
            for line in p.stdout:
                if line.startswith(marker):
                    break
            else:
                raise AssertionError(f"reproduce ended before {marker}: {p.wait()}")
        time.sleep(delay)
        p.send_signal(signal.SIGINT)
        p.communicate(timeout=180)
    finally:
        watchdog.cancel()
        if p.poll() is None:
            p.kill()
            p.wait()
        p.stdout.close()
    with errors:
        errors.seek(0)
        return p.returncode, errors.read()


def check(code: int, err: str, out: Path) -> str:
    """'' when the interrupt ended the run as it should, else what went wrong."""
    # Every line of stderr but the sweeps' progress bars (tqdm's "NN%|", drawn before the interrupt).
    said = [line for line in err.splitlines() if line.strip() and "%|" not in line]
    if code != 130:
        return f"exit code {code}"
    if len(said) != 1 or not said[0].startswith("bipedpbc reproduce: interrupted"):
        return f"stderr: {err[-2000:]}"
    if (out / "manifest.json").exists():
        return "a manifest after the interrupt"
    return ""


@pytest.mark.skipif(EXE is None, reason="the bipedpbc command is not installed")
@pytest.mark.parametrize("where, marker, delay", STAGES, ids=[s[0] for s in STAGES])
def test_ctrl_c_at_each_stage_exits_130_with_one_line(tmp_path, where, marker, delay):
    code, err = interrupt(tmp_path / "r", marker, delay)
    assert check(code, err, tmp_path / "r") == "", where


def main(tries: int, seed: int = 1) -> int:
    """Timed tries: a stage at random and an offset after it at random (0 to 0.5 s)."""
    import tempfile

    rng = random.Random(seed)
    failures = []
    for k in range(tries):
        where, marker, _ = rng.choice(STAGES)
        delay = rng.uniform(0.0, 0.1) if marker is IMPORTS else rng.uniform(0.0, 0.5)
        with tempfile.TemporaryDirectory() as d:
            try:
                code, err = interrupt(Path(d) / "r", marker, delay)
                problem = check(code, err, Path(d) / "r")
            except AssertionError as e:  # the run ended before the stage
                problem = str(e)
        print(f"try {k + 1:3d}: {where:40s} +{delay:.3f} s: {problem or 'ok'}", flush=True)
        if problem:
            failures.append((where, delay, problem))
    print(f"{tries - len(failures)} of {tries} tries ended as they should")
    return 1 if failures else 0


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tries", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    sys.exit(main(args.tries, args.seed))
