"""A user's plant in a design file: ``[plant] factory = "package.module:function"``.

The function is imported (the design file's folder is searched first, so a
``my_plant.py`` next to the file is found as ``"my_plant:build"``) and called
with the keyword arguments of ``[plant] parameters`` (a table, optional). It
returns one of:

- a :class:`~tsfuzzy.Plant`: ``model.type = "sector"`` or ``"local"`` then
  needs the plant's quasi-LPV form from its ``quasi_lpv()`` method;
- a ``(Plant, QuasiLPV)`` pair: ``"sector"`` or ``"local"`` use that form;
- a ``(Plant, TSModel)`` pair: ``model.type = "factory"`` takes that model as it is.

Anything else, a string that is not ``module:function``, an import that
fails, a name that is not a callable, or a call that raises, is a
:class:`~tsfuzzy.DesignFileError` naming ``plant.factory`` (or
``plant.parameters``): exit status 2 on the command line.

Security: a design file with ``plant.factory`` is code. Running it imports
the module it names (from the design file's folder first) and calls the
function, which can do anything a Python script can. Run only design files
you would run as Python scripts; tsfuzzy does not sandbox them.
"""

from __future__ import annotations

import importlib
import re
import sys
from pathlib import Path
from typing import Any, Callable

from ..exceptions import DesignFileError
from ..plants.base import Plant
from ..ts.lpv import QuasiLPV
from ..ts.model import TSModel

__all__ = ["parse_factory", "load_factory", "call_factory"]

_TARGET = re.compile(r"^[A-Za-z_][\w]*(\.[A-Za-z_][\w]*)*:[A-Za-z_][\w]*(\.[A-Za-z_][\w]*)*$")


def parse_factory(path: str, text: object) -> tuple[str, str]:
    """``(module, attribute)`` of a ``"package.module:function"`` string, or DesignFileError naming the key."""
    if not isinstance(text, str) or not _TARGET.match(text.strip()):
        raise DesignFileError(f"{path}: plant.factory must be a string \"package.module:function\" (a Python module "
                              f"path, a colon, a function name), got {text!r}")
    module, attr = text.strip().split(":")
    return module, attr


def load_factory(path: str, text: str) -> Callable[..., Any]:
    """Import the factory named by ``text``, searching the design file's folder first."""
    module, attr = parse_factory(path, text)
    folder = str(Path(path).resolve().parent)
    added = folder not in sys.path
    if added:
        sys.path.insert(0, folder)
    try:
        mod = importlib.import_module(module)
    except Exception as exc:  # noqa: BLE001 - any failure of the user's module is a bad design-file value
        raise DesignFileError(f"{path}: plant.factory = {text!r}: cannot import {module!r}: "
                              f"{type(exc).__name__}: {exc}") from None
    finally:
        if added:
            sys.path.remove(folder)
    obj: Any = mod
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise DesignFileError(f"{path}: plant.factory = {text!r}: module {module!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    if not callable(obj):
        raise DesignFileError(f"{path}: plant.factory = {text!r} is a {type(obj).__name__}, not a function")
    return obj


def call_factory(spec: Any) -> tuple[Plant, QuasiLPV | TSModel | None]:
    """Call ``spec.plant.factory`` with ``spec.plant.parameters``; return (plant, QuasiLPV, TSModel or None)."""
    p = spec.plant
    fn = load_factory(spec.path, p.factory)
    params = dict(p.parameters or {})
    try:
        out = fn(**params)
    except TypeError as exc:
        raise DesignFileError(f"{spec.path}: plant.parameters = {params!r} do not fit plant.factory = "
                              f"{p.factory!r}: {exc}") from None
    except Exception as exc:  # noqa: BLE001 - the user's code failed on the design file's values
        raise DesignFileError(f"{spec.path}: plant.factory = {p.factory!r} raised {type(exc).__name__}: "
                              f"{exc}") from None
    extra: QuasiLPV | TSModel | None = None
    if isinstance(out, tuple) and len(out) == 2 and isinstance(out[1], (QuasiLPV, TSModel)):
        out, extra = out
    if not isinstance(out, Plant):
        raise DesignFileError(f"{spec.path}: plant.factory = {p.factory!r} returned {type(out).__name__}; it must "
                              "return a tsfuzzy.Plant, or a (Plant, QuasiLPV) or (Plant, TSModel) pair")
    return out, extra
