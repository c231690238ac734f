"""Every backend over the IR is a ``Walker`` with a rule for every operator (``ir/walk.py``).

The walkers are found, not listed: every module of the package is imported and every subclass of
``Walker``, at any depth, is checked, so a backend added later (in ``check/`` or anywhere) is held
to the same rule. An operator a backend cannot give a meaning must be an explicit ``refuse``
rule, never a missing method: a missing one would be an internal error at run time instead of a
decision made here. Adding an operator to ``Op`` makes this test name every walker that lacks it.
"""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest

import hybridlang
from hybridlang.errors import InternalError
from hybridlang.ir.nodes import Op, apply, num
from hybridlang.ir.walk import Walker, method_name, refuse

# The modules converted from hand-written ``if op is Op.X`` chains to walkers: each must keep
# defining one (a module that goes back to a chain fails here).
WALKER_MODULES = (
    "hybridlang.ir.evaluate",
    "hybridlang.ir.exact",
    "hybridlang.ir.kleene",
    "hybridlang.ir.polynomial",
    "hybridlang.ir.printer",
    "hybridlang.ir.rest",
    "hybridlang.ir.simplify",
    "hybridlang.ir.symbolic",
    "hybridlang.sim.pycode",
    "hybridlang.sim.ensemble.vcode",
    "hybridlang.check.falsify.monitor",
)

# the bases themselves (Walker, Memo) define no rules: they are not backends
BASE_MODULE = "hybridlang.ir.walk"


def package_modules() -> list[str]:
    """Every module of the package, imported (``__main__`` would run the command line).

    Read off the file tree rather than ``pkgutil.walk_packages``, which does not descend into a
    folder without ``__init__.py`` (a namespace package, as ``sim/`` is)."""
    root = Path(hybridlang.__file__).resolve().parent
    names = []
    for path in sorted(root.rglob("*.py")):
        parts = path.relative_to(root.parent).with_suffix("").parts
        if parts[-1] == "__main__":
            continue
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        importlib.import_module(name)
        names.append(name)
    return names


def subclasses(cls: type) -> list[type]:
    """Every subclass of ``cls``, at any depth, each once."""
    found: dict[type, None] = {}
    stack = list(cls.__subclasses__())
    while stack:
        sub = stack.pop()
        if sub not in found:
            found[sub] = None
            stack.extend(sub.__subclasses__())
    return list(found)


def walkers_in(modules: list[str]) -> list[type[Walker]]:
    """The walkers defined in ``modules`` (the bases of ``ir/walk.py`` left out)."""
    wanted = set(modules) - {BASE_MODULE}
    return sorted((c for c in subclasses(Walker) if c.__module__ in wanted), key=_name)


def incomplete(walkers: list[type[Walker]]) -> dict[str, list[str]]:
    """Walker -> the operators it has no rule for, for each walker that lacks any."""
    return {_name(w): sorted(op.value for op in w.missing()) for w in walkers if w.missing()}


def without_walkers(modules: tuple[str, ...], walkers: list[type[Walker]]) -> list[str]:
    """The modules among ``modules`` that define no walker."""
    defining = {w.__module__ for w in walkers}
    return [m for m in modules if m not in defining]


def _name(cls: type) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"


@pytest.fixture(scope="module")
def package_walkers() -> list[type[Walker]]:
    return walkers_in(package_modules())


def test_every_walker_of_the_package_has_a_rule_for_every_operator(package_walkers):
    assert package_walkers, "no walker found: the search itself is broken"
    assert incomplete(package_walkers) == {}, "add the op_<name> methods (or refuse(...) rules) listed"


def test_the_converted_modules_are_walkers(package_walkers):
    assert without_walkers(WALKER_MODULES, package_walkers) == []


def test_every_module_is_found_also_in_folders_without_init():
    names = package_modules()
    assert {"hybridlang.api", "hybridlang.ir.walk", "hybridlang.sim.engine", "hybridlang.check.orchestrate"} <= set(names)
    assert "hybridlang.__main__" not in names


def test_a_partial_walker_is_found_and_named():
    """The helpers above catch what they are for: a walker missing rules, also one level down."""

    class Partial(Walker[int]):
        def op_num(self, e):
            return 0

    class Child(Partial):
        def op_add(self, e):
            return 1

    found = subclasses(Walker)
    assert Partial in found and Child in found
    report = incomplete([Partial, Child])
    assert set(report) == {_name(Partial), _name(Child)}
    assert "add" in report[_name(Partial)] and "add" not in report[_name(Child)]
    assert "num" not in report[_name(Child)] and "sub" in report[_name(Child)]
    with pytest.raises(InternalError, match="no rule for the operator 'sub'"):
        Child()(apply(Op.SUB, num(1), num(2)))


def test_a_refusal_is_a_rule_and_a_module_without_walker_is_named():
    rules = {method_name(op): refuse(ValueError, "no {op} here") for op in Op}
    refusing = type("Refusing", (Walker,), rules)
    assert incomplete([refusing]) == {}
    with pytest.raises(ValueError, match="no add here"):
        refusing()(apply(Op.ADD, num(1), num(2)))
    assert without_walkers(("hybridlang.errors", refusing.__module__), [refusing]) == ["hybridlang.errors"]
