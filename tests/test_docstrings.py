"""Executable docstrings, and every public parameter documented (numpy style).

Modelled on python-control's ``control/tests/docstrings_test.py``: for each public function
and class of the package, every parameter in the signature must appear in the docstring's
``Parameters`` section (or, for a dataclass, its ``Attributes``).
"""

import doctest
import importlib
import inspect
import pkgutil
import re

import matplotlib
import pytest

import turtlesim2d

matplotlib.use("Agg")

# Modules that need optional heavy parts (python-control) or a subprocess environment are
# still checked; only modules that cannot be imported in a plain test process are skipped.
SKIP_PREFIXES = ("turtlesim2d.runtime.script_side", "turtlesim2d.runtime.ros_site")


def package_modules():
    names = []
    for info in pkgutil.walk_packages(turtlesim2d.__path__, "turtlesim2d."):
        if info.name.startswith(SKIP_PREFIXES) or info.name.endswith("__main__"):
            continue
        names.append(info.name)
    return sorted(names)


MODULES = package_modules()


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} doctest(s) failed in {name}"


def public_callables(module):
    exported = getattr(module, "__all__", None)
    for attr, obj in vars(module).items():
        if attr.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
            continue
        if exported is not None and attr not in exported:
            continue
        if inspect.isfunction(obj):
            yield attr, obj, obj
        elif inspect.isclass(obj):
            init = obj.__dict__.get("__init__")
            if init is not None or hasattr(obj, "__dataclass_fields__"):
                yield attr, obj, obj
            for meth_name, meth in vars(obj).items():
                if not meth_name.startswith("_") and inspect.isfunction(meth):
                    yield f"{attr}.{meth_name}", meth, meth


SECTION = re.compile(r"^(\w[\w ]*)\n-+\n", re.M)
PARAMETER_SECTIONS = {"Parameters", "Other Parameters", "Attributes"}


def documented_parameters(doc):
    """Names listed in the Parameters, Other Parameters and Attributes sections."""
    names = set()
    heads = list(SECTION.finditer(doc))
    ends = [h.start() for h in heads[1:]] + [len(doc)] if heads else []
    for head, end in zip(heads, ends, strict=True):
        if head.group(1).strip() not in PARAMETER_SECTIONS:
            continue
        body = doc[head.end() : end]
        for line in body.splitlines():
            if not line or line[0].isspace():
                continue  # descriptions are indented
            for part in line.split(":", 1)[0].split(","):
                names.add(part.strip().lstrip("*"))
    return names


@pytest.mark.parametrize("name", MODULES)
def test_every_public_parameter_is_documented(name):
    module = importlib.import_module(name)
    missing = []
    for qualname, obj, target in public_callables(module):
        doc = inspect.getdoc(obj) or ""
        if not doc:
            missing.append(f"{qualname}: no docstring")
            continue
        try:
            sig = inspect.signature(target)
        except (TypeError, ValueError):
            continue
        params = [p.name for p in sig.parameters.values() if p.name not in ("self", "cls")]
        if not params:
            continue
        documented = documented_parameters(doc)
        for p in params:
            if p not in documented:
                missing.append(f"{qualname}: parameter {p!r} not in its Parameters section")
    assert not missing, "\n".join(missing)
