"""Names a plugin's compiled function reads, checked before anything compiles.

Numba finds an undefined global (a typo) only when it compiles the specialised loop that
inlines the function, at the first step, and reports it against the generated module in
the cache. :func:`check_names` reads the function's byte code and source instead when
its namespace is built (at composition) and names the function's own file and line:
undefined names, functions a bound namespace does not hold, and calls of them with the
wrong number of arguments.
"""

from __future__ import annotations

import ast
import builtins
import dis
import functools
import inspect
import textwrap
import types
from typing import Any

from .errors import PluginError

# Reading an attribute of what the previous instruction loaded.
_ATTRIBUTE = frozenset({"LOAD_ATTR", "LOAD_METHOD"})


def _line(instruction: dis.Instruction, last: int) -> int:
    positions = getattr(instruction, "positions", None)
    if positions is not None and positions.lineno is not None:
        return positions.lineno
    return last


def check_names(python: types.FunctionType, names: dict[str, Any], bound: dict[str, Any]) -> None:
    """PluginError naming ``python``'s file and line if it reads a global that is not
    in ``names`` (its globals with the bound names) nor a builtin, or calls a function
    of a bound namespace (``equation.flux``) that the namespace does not hold."""
    code = python.__code__
    where = f"compiled function {python.__qualname__} ({code.co_filename}"
    line = code.co_firstlineno
    previous = None
    for instruction in dis.get_instructions(code):
        line = _line(instruction, line)
        if instruction.opname == "LOAD_GLOBAL":
            name = instruction.argval
            if name not in names and not hasattr(builtins, name):
                raise PluginError(f"{where}, line {line}) reads the undefined name {name!r}")
        elif instruction.opname in _ATTRIBUTE and previous is not None \
                and previous.opname == "LOAD_GLOBAL" and previous.argval in bound:
            holder, attribute = previous.argval, instruction.argval
            value = bound[holder]
            if isinstance(value, types.ModuleType) and not hasattr(value, attribute):
                offered = sorted(k for k in vars(value) if not k.startswith("_"))
                raise PluginError(f"{where}, line {line}) calls {holder}.{attribute}, which "
                                  f"{holder} does not provide (it has: {', '.join(offered)})")
        previous = instruction
    _check_calls(python, bound, where)


def _arity(function: Any) -> tuple[int, int] | None:
    """The fewest and most positional arguments ``function`` (compiled or not) takes."""
    python = getattr(function, "py_func", function)
    try:
        parameters = inspect.signature(python).parameters.values()
    except (TypeError, ValueError):
        return None
    positional = [p for p in parameters if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    if any(p.kind == p.VAR_POSITIONAL for p in parameters):
        return None
    return sum(p.default is p.empty for p in positional), len(positional)


@functools.lru_cache(maxsize=None)
def _calls(code: types.CodeType, python: types.FunctionType) -> tuple:
    """``(holder, function, positional arguments, line)`` of every call
    ``holder.function(...)`` in ``python``'s source without keywords or starred
    arguments (none without source). Memoised per code object: a run builds many
    namespaces over the same functions."""
    try:
        lines, first = inspect.getsourcelines(python)
        tree = ast.parse(textwrap.dedent("".join(lines)))
    except (OSError, TypeError, SyntaxError):
        return ()
    return tuple((node.func.value.id, node.func.attr, len(node.args), first + node.lineno - 1)
                 for node in ast.walk(tree)
                 if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                 and isinstance(node.func.value, ast.Name) and not node.keywords
                 and not any(isinstance(a, ast.Starred) for a in node.args))


def _check_calls(python: types.FunctionType, bound: dict[str, Any], where: str) -> None:
    """Calls of a bound namespace's functions with a number of positional arguments
    their signature does not take."""
    for holder, attribute, given, line in _calls(python.__code__, python):
        if holder not in bound:
            continue
        target = getattr(bound[holder], attribute, None)
        arity = _arity(target) if target is not None else None
        if arity is None:
            continue
        fewest, most = arity
        if not fewest <= given <= most:
            expected = str(most) if fewest == most else f"{fewest} to {most}"
            raise PluginError(f"{where}, line {line}) calls {holder}.{attribute} with "
                              f"{given} arguments; it takes {expected}")
