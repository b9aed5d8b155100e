"""A thin ctypes binding of the FMI 2.0 co-simulation C API, for calling BipedWalker.so directly
(misuse included: NULL instances, wrong states, bad value references). Messages that the FMU
sends to the logger are collected per instance."""
from __future__ import annotations

import ctypes as C
from pathlib import Path
from typing import Dict, List, Sequence, Tuple

OK, WARNING, DISCARD, ERROR, FATAL, PENDING = range(6)
MODEL_EXCHANGE, CO_SIMULATION = 0, 1
DO_STEP_STATUS, PENDING_STATUS, LAST_SUCCESSFUL_TIME, TERMINATED = range(4)

LOGGER = C.CFUNCTYPE(None, C.c_void_p, C.c_char_p, C.c_int, C.c_char_p, C.c_char_p)
ALLOCATE = C.CFUNCTYPE(C.c_void_p, C.c_size_t, C.c_size_t)
FREE = C.CFUNCTYPE(None, C.c_void_p)
STEP_FINISHED = C.CFUNCTYPE(None, C.c_void_p, C.c_int)


class Callbacks(C.Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", ALLOCATE), ("freeMemory", FREE),
                ("stepFinished", STEP_FINISHED), ("componentEnvironment", C.c_void_p)]


_c, _p, _u, _d, _i, _s = C.c_void_p, C.POINTER, C.c_uint, C.c_double, C.c_int, C.c_size_t
_SIGNATURES = {
    # name: (restype, argtypes)
    "fmi2GetTypesPlatform": (C.c_char_p, []),
    "fmi2GetVersion": (C.c_char_p, []),
    "fmi2SetDebugLogging": (_i, [_c, _i, _s, _p(C.c_char_p)]),
    "fmi2Instantiate": (_c, [C.c_char_p, _i, C.c_char_p, C.c_char_p, _p(Callbacks), _i, _i]),
    "fmi2FreeInstance": (None, [_c]),
    "fmi2SetupExperiment": (_i, [_c, _i, _d, _d, _i, _d]),
    "fmi2EnterInitializationMode": (_i, [_c]),
    "fmi2ExitInitializationMode": (_i, [_c]),
    "fmi2Terminate": (_i, [_c]),
    "fmi2Reset": (_i, [_c]),
    "fmi2GetReal": (_i, [_c, _p(_u), _s, _p(_d)]),
    "fmi2GetInteger": (_i, [_c, _p(_u), _s, _p(_i)]),
    "fmi2GetBoolean": (_i, [_c, _p(_u), _s, _p(_i)]),
    "fmi2GetString": (_i, [_c, _p(_u), _s, _p(C.c_char_p)]),
    "fmi2SetReal": (_i, [_c, _p(_u), _s, _p(_d)]),
    "fmi2SetInteger": (_i, [_c, _p(_u), _s, _p(_i)]),
    "fmi2SetBoolean": (_i, [_c, _p(_u), _s, _p(_i)]),
    "fmi2SetString": (_i, [_c, _p(_u), _s, _p(C.c_char_p)]),
    "fmi2GetFMUstate": (_i, [_c, _p(_c)]),
    "fmi2SetFMUstate": (_i, [_c, _c]),
    "fmi2FreeFMUstate": (_i, [_c, _p(_c)]),
    "fmi2SerializedFMUstateSize": (_i, [_c, _c, _p(_s)]),
    "fmi2SerializeFMUstate": (_i, [_c, _c, C.c_char_p, _s]),
    "fmi2DeSerializeFMUstate": (_i, [_c, C.c_char_p, _s, _p(_c)]),
    "fmi2GetDirectionalDerivative": (_i, [_c, _p(_u), _s, _p(_u), _s, _p(_d), _p(_d)]),
    "fmi2SetRealInputDerivatives": (_i, [_c, _p(_u), _s, _p(_i), _p(_d)]),
    "fmi2GetRealOutputDerivatives": (_i, [_c, _p(_u), _s, _p(_i), _p(_d)]),
    "fmi2DoStep": (_i, [_c, _d, _d, _i]),
    "fmi2CancelStep": (_i, [_c]),
    "fmi2GetStatus": (_i, [_c, _i, _p(_i)]),
    "fmi2GetRealStatus": (_i, [_c, _i, _p(_d)]),
    "fmi2GetIntegerStatus": (_i, [_c, _i, _p(_i)]),
    "fmi2GetBooleanStatus": (_i, [_c, _i, _p(_i)]),
    "fmi2GetStringStatus": (_i, [_c, _i, _p(C.c_char_p)]),
}
FUNCTIONS = tuple(_SIGNATURES)
INSTANCE_FUNCTIONS = tuple(n for n in FUNCTIONS if n not in ("fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2Instantiate"))


class Library:
    """BipedWalker.so loaded with ctypes, typed; `messages` collects what every instance logs as
    (instance name, status, category, message)."""

    def __init__(self, unzipped: Path, guid: str):
        self.unzipped = Path(unzipped)
        self.guid = guid
        self.resources = (self.unzipped / "resources").as_uri()
        self.dll = C.CDLL(str(self.unzipped / "binaries" / "linux64" / "BipedWalker.so"))
        for name, (res, args) in _SIGNATURES.items():
            f = getattr(self.dll, name)
            f.restype, f.argtypes = res, args
        self.messages: List[Tuple[str, int, str, str]] = []

        def log(env, name, status, category, message):
            self.messages.append((name.decode(), status, category.decode(), message.decode()))

        self._logger = LOGGER(log)
        self.callbacks = Callbacks(self._logger, ALLOCATE(), FREE(), STEP_FINISHED(), None)

    def __getattr__(self, name):
        return getattr(self.dll, name)

    def instantiate(self, name="walker", kind=CO_SIMULATION, guid=None, resources=None, logging=True,
                    callbacks=True):
        return self.dll.fmi2Instantiate(name.encode() if name is not None else None, kind,
                                        (guid or self.guid).encode(),
                                        (resources or self.resources).encode() if resources != "" else None,
                                        C.byref(self.callbacks) if callbacks else None, 0, int(logging))

    def errors_since(self, n: int, name: str = None) -> List[str]:
        """Error messages logged after the first n messages (of instance `name`, or any)."""
        return [m for (who, st, cat, m) in self.messages[n:] if st == ERROR and (name is None or who == name)]


def refs(values: Sequence[int]):
    return (C.c_uint * len(values))(*values)


class Instance:
    """Convenience calls on one component; value references by variable name."""

    def __init__(self, lib: Library, vrs: Dict[str, Tuple[str, int]], name="walker", **kw):
        self.lib, self.vrs, self.name = lib, vrs, name
        self.c = lib.instantiate(name=name, **kw)
        assert self.c, lib.messages[-1:]

    def free(self):
        if self.c:
            self.lib.fmi2FreeInstance(self.c)
            self.c = None

    def init(self, start=0.0, stop=None, tolerance=None, **values):
        lib = self.lib
        assert lib.fmi2SetupExperiment(self.c, tolerance is not None, tolerance or 0.0, start, stop is not None,
                                       stop or 0.0) == OK
        self.set(**values)
        assert lib.fmi2EnterInitializationMode(self.c) == OK
        assert lib.fmi2ExitInitializationMode(self.c) == OK, lib.messages[-1:]

    def set(self, **values):
        for name, value in values.items():
            kind, vr = self.vrs[name.replace("__", ".")]
            if kind == "Real":
                st = self.lib.fmi2SetReal(self.c, refs([vr]), 1, (C.c_double * 1)(value))
            elif kind == "Boolean":
                st = self.lib.fmi2SetBoolean(self.c, refs([vr]), 1, (C.c_int * 1)(int(value)))
            else:
                st = self.lib.fmi2SetInteger(self.c, refs([vr]), 1, (C.c_int * 1)(value))
            assert st == OK, (name, self.lib.messages[-1:])

    def get(self, *names):
        out = []
        for name in names:
            kind, vr = self.vrs[name]
            buf = (C.c_double * 1)() if kind == "Real" else (C.c_int * 1)()
            f = {"Real": self.lib.fmi2GetReal, "Boolean": self.lib.fmi2GetBoolean}.get(kind, self.lib.fmi2GetInteger)
            assert f(self.c, refs([vr]), 1, buf) == OK, (name, self.lib.messages[-1:])
            out.append(buf[0])
        return out if len(out) > 1 else out[0]

    def step(self, t, h):
        return self.lib.fmi2DoStep(self.c, t, h, 1)
