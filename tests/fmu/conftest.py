"""Fixtures of the FMU tests: the packaged BipedWalker.fmu, extracted once per session, its
model description and a ctypes handle on its binary."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Dict, Tuple

import pytest

import fmpy

from fmu_capi import Library


@pytest.fixture(scope="session")
def fmu_file() -> Path:
    """The installed package's FMU, or $BIPEDPBC_FMU (e.g. a build tree's, while developing)."""
    if os.environ.get("BIPEDPBC_FMU"):
        return Path(os.environ["BIPEDPBC_FMU"])
    from bipedpbc.fmu import fmu_path
    return fmu_path()


@pytest.fixture(scope="session")
def model_description(fmu_file):
    return fmpy.read_model_description(str(fmu_file))


@pytest.fixture(scope="session")
def unzipped(fmu_file, tmp_path_factory) -> Path:
    # A space and a '%' in the path: the resource URI must be decoded, not used verbatim.
    return Path(fmpy.extract(str(fmu_file), str(tmp_path_factory.mktemp("fmu 100%") / "BipedWalker")))


@pytest.fixture(scope="session")
def binary(unzipped) -> Path:
    return unzipped / "binaries" / "linux64" / "BipedWalker.so"


@pytest.fixture(scope="session")
def vrs(model_description) -> Dict[str, Tuple[str, int]]:
    """name -> (base type, value reference)."""
    return {v.name: (v.type, v.valueReference) for v in model_description.modelVariables}


@pytest.fixture(scope="session")
def lib(unzipped, model_description) -> Library:
    return Library(unzipped, model_description.guid)
