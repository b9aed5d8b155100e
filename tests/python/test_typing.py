"""Typing of the installed package: the wheel ships bipedpbc/_core.pyi (generated at build time by
pybind11-stubgen from the module it sits next to) and py.typed, and mypy accepts the examples
against them."""
import ast
import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

import bipedpbc._core as core

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ["examples/python", "examples/fmpy"]
PACKAGE = Path(importlib.util.find_spec("bipedpbc._core").origin).parent


def test_package_ships_the_stub_and_py_typed():
    assert (PACKAGE / "py.typed").is_file()
    stub = PACKAGE / "_core.pyi"
    assert stub.is_file(), f"{stub} is missing: the build did not install the generated stub"
    tree = ast.parse(stub.read_text(encoding="utf-8"))
    declared = {t.id for node in tree.body if isinstance(node, (ast.Assign, ast.AnnAssign))
                for t in (node.targets if isinstance(node, ast.Assign) else [node.target]) if isinstance(t, ast.Name)}
    declared |= {node.name for node in tree.body if isinstance(node, (ast.ClassDef, ast.FunctionDef))}
    public = {name for name in dir(core) if not name.startswith("_")}
    assert public <= declared, f"the stub is from another build: it lacks {sorted(public - declared)}"
    gait = next(node for node in tree.body if isinstance(node, ast.ClassDef) and node.name == "Gait")
    assert "default" in {node.name for node in gait.body if isinstance(node, ast.FunctionDef)}


def test_mypy_accepts_the_examples(tmp_path):
    if importlib.util.find_spec("mypy") is None:
        pytest.skip("mypy is not installed (pip install '.[test]' brings it)")
    cmd = [sys.executable, "-m", "mypy", *EXAMPLES, "--strict", "--ignore-missing-imports",
           "--cache-dir", str(tmp_path / "mypy_cache")]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, f"{' '.join(cmd[1:])} failed:\n{r.stdout}{r.stderr}"
