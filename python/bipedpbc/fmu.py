"""The FMI 2.0 co-simulation unit BipedWalker.fmu that ships with the package (built from fmu/ by
`pip install .`; its variables and behaviour are described in fmu/README.md)."""
from __future__ import annotations

import os
import shutil
from importlib import resources
from pathlib import Path
from typing import Union

from .files import write_with

FMU_NAME = "BipedWalker.fmu"


def fmu_path() -> Path:
    """Path of the packaged BipedWalker.fmu. Raises FileNotFoundError if the package was built
    without it (BIPEDPBC_BUILD_FMU=OFF)."""
    candidates = [Path(__file__).resolve().parent / "data" / FMU_NAME]
    try:  # editable installs keep built files apart from the sources; resources sees both
        candidates.insert(0, Path(str(resources.files(__package__) / "data" / FMU_NAME)))
    except (TypeError, ValueError):
        pass
    for path in candidates:
        if path.is_file():
            return path
    raise FileNotFoundError(f"{FMU_NAME} is not in the installed package: build it with BIPEDPBC_BUILD_FMU=ON "
                            "(the default of `pip install .`; it needs fmpy installed for the FMI headers)")


def write_fmu(path: Union[str, Path]) -> Path:
    """Copies the packaged FMU to `path` (a file name, or a directory to put BipedWalker.fmu in:
    an existing one or a path ending in a separator; parents are created) and returns the
    written path."""
    out = Path(path)
    if out.is_dir() or str(path).endswith(("/", os.sep)):
        out = out / FMU_NAME
    out.parent.mkdir(parents=True, exist_ok=True)
    source = fmu_path()
    return write_with(out, lambda tmp: shutil.copyfile(source, tmp))  # whole or not at all
