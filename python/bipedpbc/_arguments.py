"""One-line errors for a wrong call into the compiled core: pybind11 answers a call it cannot
match with every overload's full signature and the repr of every argument; a user gets instead
`Model.forward_dynamics takes (q, dq, u); it was given (ndarray, ndarray)`."""
from __future__ import annotations

import functools
import re

from . import _core

_OVERLOAD = re.compile(r"^\s+\d+\. [\w.]*\((.*)\)(?: -> .*)?$", re.M)
_NAME = re.compile(r"(?:^|, )\*{0,2}(\w+)(?:: |$|,)")


def _signatures(message: str) -> str:
    """'(q, dq, u)' (' or '-joined for overloads) from pybind11's message."""
    found = []
    for params in _OVERLOAD.findall(message):
        names = [n for n in _NAME.findall(params) if n != "self"]
        signature = "(" + ", ".join(names) + ")"
        if signature not in found:  # overloads for other types (Model, RobotModel) name the same
            found.append(signature)
    return " or ".join(found) or "other arguments"


def _checked(fn, label: str, skip: int):
    """fn, with pybind11's overload error for fn itself (not for a call inside it) in one line."""
    mismatch = (f"{fn.__name__}(): incompatible function arguments", f"{fn.__name__}(): incompatible constructor")

    @functools.wraps(fn)
    def call(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except TypeError as e:
            text = str(e)
            if not text.startswith(mismatch):
                raise
            given = [type(a).__name__ for a in args[skip:]] + [f"{k}={type(v).__name__}" for k, v in kwargs.items()]
            raise TypeError(f"{label} takes {_signatures(text)}; it was given ({', '.join(given)})") from None
    return call


# What a Python subclass of bp.Controller may define: the C++ side looks these names up on the
# object's type, and a wrapper there would read as an override (and recurse).
_OVERRIDABLE = {"torque", "lyapunov"}


def install() -> None:
    for name, obj in list(vars(_core).items()):
        if isinstance(obj, type):
            for attr, member in list(vars(obj).items()):
                kind = type(member).__name__
                if (attr.startswith("_") and attr != "__init__") or attr in _OVERRIDABLE:
                    continue
                if kind == "instancemethod":
                    label = name if attr == "__init__" else f"{name}.{attr}"
                    setattr(obj, attr, _checked(member.__func__, label, 1))
                elif kind == "staticmethod":
                    setattr(obj, attr, staticmethod(_checked(member.__func__, f"{name}.{attr}", 0)))
        elif type(obj).__name__ == "builtin_function_or_method" and not name.startswith("_"):
            setattr(_core, name, _checked(obj, name, 0))
