"""One-line errors for a wrong call into the compiled core: pybind11 answers a call it cannot
match with every overload's full signature and the repr of every argument; a user gets instead
`Model.forward_dynamics takes (q, dq, u); it was given (ndarray, ndarray)`."""
from __future__ import annotations

import functools
import re

import numpy as np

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


def _checked_property(prop: property, label: str) -> property:
    """prop, whose setter refuses a value of the wrong type in one line (pybind11 would list the
    setter's signature and the object's repr) and takes only True or False where it holds a bool
    (pybind11 would take None as False)."""
    fset = prop.fset

    def set_value(obj, value):
        if isinstance(prop.fget(obj), bool) and not isinstance(value, (bool, np.bool_)):
            raise TypeError(f"{label} must be True or False, got {value!r}")
        try:
            fset(obj, value)
        except TypeError as e:
            if "incompatible function arguments" not in str(e):
                raise
            kind = type(prop.fget(obj)).__name__
            bound = " that its C++ field holds" if isinstance(value, int) else ""
            raise TypeError(f"{label} must be {'an' if kind[0] in 'aeiou' else 'a'} {kind}{bound}, got {value!r}") from None

    return property(prop.fget, set_value, prop.fdel, prop.__doc__)


def install() -> None:
    for name, obj in list(vars(_core).items()):
        if isinstance(obj, type):
            for attr, member in list(vars(obj).items()):
                kind = type(member).__name__
                if (attr.startswith("_") and attr != "__init__") or attr in _OVERRIDABLE:
                    continue
                if isinstance(member, property) and member.fset is not None:
                    setattr(obj, attr, _checked_property(member, f"{name}.{attr}"))
                elif kind == "instancemethod":
                    label = name if attr == "__init__" else f"{name}.{attr}"
                    setattr(obj, attr, _checked(member.__func__, label, 1))
                elif kind == "staticmethod":
                    setattr(obj, attr, staticmethod(_checked(member.__func__, f"{name}.{attr}", 0)))
        elif type(obj).__name__ == "builtin_function_or_method" and not name.startswith("_"):
            setattr(_core, name, _checked(obj, name, 0))
