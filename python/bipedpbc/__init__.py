"""bipedpbc: passivity-based (IDA-PBC) walking control of planar biped robots.

The compiled core (C++ via pybind11) holds the model, the port-Hamiltonian form, the virtual
constraints and the hybrid zero dynamics; gait design, analysis, plots and the command line
live in this package.
"""
from importlib import resources as _resources

from . import _arguments

_arguments.install()  # before any name is taken from _core

from ._core import (  # noqa: F401,E402
    ControlOutput,
    Controller,
    Error,
    Gait,
    HzdAnalysis,
    IdaPbc,
    ImpactResult,
    IoLinearization,
    LegSegment,
    Link,
    Model,
    Outcome,
    OutputPd,
    Parameters,
    PassivityHzd,
    PhForm,
    RobotDescription,
    RobotGait,
    RobotLaw,
    RobotModel,
    RobotSimulator,
    RobotZeroDynamics,
    SimulationOptions,
    Simulator,
    Status,
    StepRecord,
    ZeroDynamics,
    __version__,
    bezier,
)

DEFAULT_GAIT_FILE = "rabbit_T0.5_S0.4.json"


def robots() -> dict[str, str]:
    """The shipped robot descriptions: name -> path of the file (docs/files.md, docs/model.md)."""
    folder = _resources.files(__name__) / "data" / "robots"
    return {entry.name[:-len(".json")]: str(entry) for entry in sorted(folder.iterdir(), key=lambda e: e.name)
            if entry.name.endswith(".json")}


# The shipped gait of each shipped robot (docs/gait.md): designed by `bipedpbc design-gait --robot`.
# Name -> path of the file, as robots() gives them: bp.load_gait(bp.SHIPPED_GAITS["rabbit"]) works.
SHIPPED_GAITS = {robot: str(_resources.files(__name__) / "data" / file) for robot, file in (
    ("rabbit", DEFAULT_GAIT_FILE), ("three_link", "three_link_T0.6_S0.6.json"),
    ("seven_link", "seven_link_T0.5_S0.4.json"))}


def _default_gait(robot: str | None = None) -> Gait | RobotGait:
    """The shipped gait of `robot` (None: RABBIT's optimized T = 0.5 s, S = 0.4 m gait, docs/gait.md):
    a Gait for RABBIT, a RobotGait for the others. Gait.default() (bound in _core) calls this."""
    shipped = robots()
    if robot is not None and robot not in shipped:
        raise Error(f"unknown robot {robot!r}: the shipped robots are {', '.join(shipped)}")
    path = SHIPPED_GAITS[robot or "rabbit"]
    return Gait.load(path) if robot in (None, "rabbit") else RobotGait.load(path)


def _shipped_gait_of(robot: RobotDescription) -> Gait | RobotGait:
    """The shipped gait of a robot description that is not five-link, found by its name; an
    Error naming the mismatch when no shipped robot of that name has its links."""
    if robot.name not in robots():
        raise Error(f"robot {robot.name!r} has no shipped gait: give one with --gait (design-gait --robot writes one)")
    shipped = RobotDescription.load(robots()[robot.name])
    if shipped.dof != robot.dof:
        raise Error(f"robot {robot.name!r} has {robot.dof} links, but the shipped {robot.name} has {shipped.dof}: "
                    "its shipped gait does not fit; give a gait with --gait (design-gait --robot writes one)")
    return _default_gait(robot.name)


from . import _repr  # noqa: E402

_repr.install()

from .simulation import (  # noqa: E402
    CASE_STUDY_Q_OFFSET, CASE_STUDY_VELOCITY_SCALE, CONTROLLERS, DEFAULT_RATE, REGISTRY, Interrupted,
    RobotController, SimulationResult, load_gait,
    controller_gains, make_controller, off_orbit_state, orbit_state, simulate)

__all__ = ["ControlOutput", "Controller", "Error", "Gait", "HzdAnalysis", "IdaPbc", "ImpactResult", "IoLinearization",
           "LegSegment", "Link", "Model", "Outcome", "OutputPd", "Parameters", "PassivityHzd", "PhForm", "RobotController",
           "RobotDescription", "RobotGait", "RobotLaw", "RobotModel", "RobotSimulator", "RobotZeroDynamics",
           "SimulationOptions", "Simulator", "Status",
           "StepRecord", "ZeroDynamics", "__version__", "bezier", "CASE_STUDY_Q_OFFSET", "CASE_STUDY_VELOCITY_SCALE",
           "CONTROLLERS", "DEFAULT_RATE", "Interrupted", "REGISTRY", "SimulationResult", "controller_gains", "make_controller",
           "load_gait", "off_orbit_state", "orbit_state", "robots", "simulate"]
