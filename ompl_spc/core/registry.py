"""Systems by name: the built-ins, systems registered in this process, and factories named
``"package.module:factory"`` (imported from the current folder and ``PYTHONPATH``).

``system_from(name, params)`` is what every problem file's ``"system"`` and ``"params"``
go through; the same name and params give the same system object (so that systems compare
by identity and what a system prepares is shared).
"""

from __future__ import annotations

import copy
import importlib
import json
import os
import sys

from .errors import InputError
from .robots import BUILTIN
from .system import SymmetricSystem

_registered = {}
_made = {}


def register_system(name: str, factory):
    """Make ``name`` usable as ``"system"`` in problem files: ``factory(params)`` returns a
    ``SymmetricSystem``."""
    if not isinstance(name, str) or not name or ":" in name:
        raise InputError("name", f"must be a non-empty string without ':', got {name!r}")
    if name in BUILTIN:
        raise InputError("name", f"{name!r} is a built-in system")
    if not callable(factory):
        raise InputError("factory", f"must be callable, got {factory!r}")
    _registered[name] = factory
    for key in [k for k in _made if k[0] == name]:
        del _made[key]


def names() -> list[str]:
    """Built-in and registered system names."""
    return [*BUILTIN, *_registered]


def system_from(name, params=None) -> SymmetricSystem:
    """The system ``name`` (built-in, registered, or ``"package.module:factory"``) made with
    ``params``; ``InputError`` names the field ("system", or inside "params")."""
    if not isinstance(name, str) or not name:
        raise InputError("system", f"must be a system name, got {name!r}")
    params = {} if params is None else params
    if not isinstance(params, dict):
        raise InputError("params", "must be a JSON object")
    try:
        key = (name, json.dumps(params, sort_keys=True))
    except (TypeError, ValueError):
        raise InputError("params", "must hold JSON values only") from None
    if key not in _made:
        _made[key] = _make(name, params)
    return _made[key]


def _make(name, params):
    if name in BUILTIN:
        return BUILTIN[name](params)  # checks its own params, naming "params.*"
    factory = _registered.get(name) or _import(name)
    try:
        system = factory(copy.deepcopy(params))
    except InputError as err:
        raise InputError("system", f"{name}: {err}") from None
    except Exception as err:  # the user's code: any failure is reported as one line
        raise InputError("system", f"{name}: the factory failed: {type(err).__name__}: "
                         f"{err}") from None
    if not isinstance(system, SymmetricSystem):
        raise InputError("system", f"{name}: the factory returned {type(system).__name__}, "
                         "not an ompl_spc.SymmetricSystem")
    system = copy.copy(system)
    system.source, system.params = name, copy.deepcopy(params)
    return system


def _import(name):
    """The factory of ``"package.module:factory"``."""
    module_name, colon, attribute = name.partition(":")
    if not colon or not module_name or not attribute:
        known = ", ".join(names())
        raise InputError("system", f"unknown system {name!r}; expected one of {known}, or "
                         "'package.module:factory'")
    here = os.getcwd()
    added = here not in sys.path
    if added:
        sys.path.insert(0, here)
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as err:
        missing = err.name or ""
        if missing and not (module_name == missing or module_name.startswith(missing + ".")):
            raise InputError("system", f"{module_name!r} (for {name!r}) imports {missing!r}, "
                             "which is not installed") from None
        raise InputError("system", f"cannot import {module_name!r} for {name!r}: no module "
                         f"{missing or module_name!r} in {_searched(here)}") from None
    except Exception as err:
        raise InputError("system", f"cannot import {module_name!r} for {name!r}: "
                         f"{type(err).__name__}: {err}") from None
    finally:
        if added:
            sys.path.remove(here)
    factory = getattr(module, attribute, None)
    if not callable(factory):
        raise InputError("system", f"{module_name!r} has no factory {attribute!r}")
    return factory


def _searched(here) -> str:
    """Where a ``"module:factory"`` was looked for, in words: the current folder,
    ``PYTHONPATH``, and the other folders on ``sys.path`` outside the Python installation
    (the command line adds the problem file's folder)."""
    pythonpath = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    installed = tuple(os.path.join(os.path.abspath(p), "") for p in
                      {sys.prefix, sys.base_prefix, sys.exec_prefix, sys.base_exec_prefix})
    known = {os.path.abspath(p) for p in [here, *pythonpath]}
    others = []
    for entry in sys.path:
        if not isinstance(entry, str) or not entry:
            continue
        folder = os.path.abspath(entry)
        if folder not in known and not os.path.join(folder, "").startswith(installed) \
                and folder not in others:
            others.append(folder)
    where = [f"the current folder {here}",
             f"PYTHONPATH {os.pathsep.join(pythonpath)}" if pythonpath else
             "PYTHONPATH (not set)", *others]
    return ", ".join(where[:-1]) + " or " + where[-1]


def make_system(name: str, limits=None, curvature=None) -> SymmetricSystem:
    """A built-in system by name; ``limits`` override the defaults (a mapping of any of v,
    omega, a, rho to (low, high)); the needle needs ``curvature`` > 0."""
    params = {}
    if limits is not None:
        params["limits"] = {k: list(v) for k, v in dict(limits).items()}
    if curvature is not None:
        params["curvature"] = curvature
    return system_from(name, params)
