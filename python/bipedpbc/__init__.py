"""bipedpbc: passivity-based (IDA-PBC) walking control of planar biped robots.

The compiled core (C++ via pybind11) holds the model and the port-Hamiltonian form; gait
design, analysis, plots and the command line live in this package.
"""
from ._core import (  # noqa: F401
    Error,
    Gait,
    HzdAnalysis,
    ZeroDynamics,
    bezier,
    ImpactResult,
    Link,
    Model,
    Parameters,
    PhForm,
    Status,
    __version__,
)

__all__ = ["Error", "Gait", "HzdAnalysis", "ZeroDynamics", "bezier", "ImpactResult", "Link", "Model", "Parameters", "PhForm", "Status", "__version__"]
