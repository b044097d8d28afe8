"""Compile the core's loops once per combination of plugins, and cache them on disk.

The core's hot loops (the pair loop, the per-particle loops) are written once, in
*template* modules whose free names (``equation``, ``riemann``, ``reconstruction``,
``kernel``, ``interaction``) and constants (``DIM``, ...) are bound per combination of
plugins. Numba cannot do this with first-class functions: a compiled function that
receives another one as an argument or closure variable gets a new cache key in every
process (the key holds the object's address), so it would be compiled again each time.

So the specialisation is by source. ``specialise(template, bindings, constants)``
copies the template's text to a file in the cache directory whose name is a hash of
everything that decides the machine code (the template, the source files of every
function bound and of the compiled helpers they and the template call, the constants,
numba's and Python's versions; below), imports it, binds the names, and lets numba's
own ``cache=True`` serve every later process from that file.
Plugin functions are inlined (``inline='always'``) into the loop, together with the
compiled helpers they call, so that no call boundary is left in a hot loop. Everything
is compiled with ``error_model='numpy'``: with Python's error model every division
carries a ZeroDivisionError branch, and those exception exits stop numba from pruning
the reference counting of array arguments (docs/performance.md, "Design
measurements"). A division by zero gives inf or NaN instead, which the
admissibility check after every step reports.

The hash covers every file whose code ends up in the machine code, because numba's own
index keys only on the generated file (its timestamp and size) and would load stale
code after an edit anywhere else: the template; the files of the bound functions and
of every compiled helper they call, recursively (``Dispatcher``, ``@intrinsic``,
``@vectorize``, also as ``module.helper`` or through a closure); the files of the
compiled helpers the template calls from other modules, recursively (for example
``core/scratch.py``, which ``core/pairs.py`` imports); and the values of the constant
globals all of these read (numba freezes them). A file that no compiled code of a
combination reaches is not in its hash: editing ``equations/tait.py`` leaves the Euler
combinations cached. Not seen: the implementation of an ``@overload`` in another file
than the function it overloads, and anything a plain Python function computes at import.
Each file is hashed once per process, when a specialisation first needs it.

The generated modules are written to ``specialised/`` in the cache directory, and numba
caches their machine code, like that of every other compiled function, in its
``numba/`` (core/cache.py, which also says why the directory must be the user's own:
``specialise`` refuses one that is not, before writing or importing anything there).
"""

from __future__ import annotations

import enum
import hashlib
import importlib.util
import marshal
import os
import sys
import tempfile
import types
from pathlib import Path
from typing import Any

import numba
import numpy as np
from numba.core.dispatcher import Dispatcher
from numba.core.extending import _Intrinsic

from .cache import compiles_parallel, trusted_directory
from .compiled_names import check_names

_modules: dict[str, types.ModuleType] = {}
# Per process: a file's hash (the first one read stands for the code imported), the
# tokens of what a function's or a template's compiled code depends on.
_file_hashes: dict[str, str] = {}
_dependencies: dict[tuple, frozenset[str]] = {}
# Tokens that are not file paths.
_TOKENS = ("code:", "constant:", "function:", "global:")
# Packages whose code numba's version stands for (overloads of numpy live in numba).
_COVERED = {"numba", "numpy", "llvmlite"}


class Namespace(types.ModuleType):
    """The compiled functions of one component, as attributes (``equation.flux``)."""

    def __init__(self, name: str, functions: dict[str, Any], sources: set[str]):
        super().__init__(name)
        for key, value in functions.items():
            setattr(self, key, value)
        self.__sources__ = frozenset(sources)


def _python_function(function: Any) -> types.FunctionType:
    if isinstance(function, Dispatcher):
        return function.py_func
    if isinstance(function, types.FunctionType):
        return function
    raise TypeError(f"{function!r} is not a function numba can compile")


def _source_token(code: types.CodeType) -> str:
    """The file that defines a function, or for a function without one (typed in an
    interpreter or notebook) a hash of its compiled code."""
    if os.path.isfile(code.co_filename):
        return code.co_filename
    return "code:" + hashlib.sha256(marshal.dumps(code)).hexdigest()


def _inline_copy(function: Any, extra_globals: dict[str, Any], memo: dict, sources: set[str]):
    """An ``inline='always'`` dispatcher of ``function`` whose globals also hold
    ``extra_globals``; compiled helpers it calls are inlined the same way."""
    python = _python_function(function)
    key = (python.__code__, id(extra_globals))
    if key in memo:
        return memo[key]
    namespace = dict(python.__globals__)
    namespace.update(extra_globals)
    check_names(python, namespace, extra_globals)
    copy = types.FunctionType(python.__code__, namespace, python.__name__,
                              python.__defaults__, python.__closure__)
    copy.__qualname__ = python.__qualname__
    copy.__module__ = python.__module__
    copy.__doc__ = python.__doc__
    dispatcher = numba.njit(inline="always", error_model="numpy")(copy)
    memo[key] = dispatcher
    sources.add(_source_token(python.__code__))
    for name in python.__code__.co_names:
        value = namespace.get(name)
        if name not in extra_globals and isinstance(value, Dispatcher):
            namespace[name] = _inline_copy(value, extra_globals, memo, sources)
    return dispatcher


def namespace(name: str, functions: dict[str, Any], **bound: Any) -> Namespace:
    """Inline copies of ``functions`` that see the namespaces (or constants) in ``bound``
    by name; numba freezes a constant's value into the compiled code."""
    memo: dict = {}
    sources: set[str] = set()
    for key, other in bound.items():
        if isinstance(other, Namespace):
            sources |= other.__sources__
        else:
            sources.add(f"constant:{key}={_token(other)}")
    compiled = {key: _inline_copy(fn, dict(bound), memo, sources) for key, fn in functions.items()}
    # What the inlined code calls or reads besides the bound names: compiled helpers
    # it does not inline (intrinsics, ``module.helper``), their files, frozen globals.
    skip = frozenset(bound)
    for fn in functions.values():
        sources |= function_dependencies(_python_function(fn), skip)
    # Which function is bound under which name decides the code as much as the source
    # files do: two namespaces over one file must not share a cache entry.
    for key, fn in functions.items():
        python = _python_function(fn)
        sources.add(f"function:{name}.{key}={python.__module__}.{python.__qualname__}")
    return Namespace(name, compiled, sources)


def _compiled_python(value: Any) -> types.FunctionType | None:
    """The Python function behind something compiled code can call, else None."""
    if isinstance(value, Dispatcher):
        return value.py_func
    if isinstance(value, _Intrinsic):
        return value._defn
    dispatcher = getattr(value, "_dispatcher", None)      # @vectorize (DUFunc)
    return dispatcher.py_func if isinstance(dispatcher, Dispatcher) else None


def _frozen(value: Any) -> bool:
    """Whether numba freezes ``value`` as a constant, with a repr stable across processes."""
    if isinstance(value, tuple):
        return all(_frozen(item) for item in value)
    return value is None or isinstance(value, (bool, int, float, complex, str, bytes,
                                               np.generic, np.ndarray, enum.Enum))


def _global_names(code: types.CodeType) -> set[str]:
    """The global and attribute names a code object and the code nested in it read."""
    names = set(code.co_names)
    for constant in code.co_consts:
        if isinstance(constant, types.CodeType):
            names |= _global_names(constant)
    return names


def _filled(cell) -> bool:
    try:
        cell.cell_contents
    except ValueError:
        return False
    return True


def _walk(python: types.FunctionType, skip: frozenset, seen: set, tokens: set) -> None:
    """Add to ``tokens`` the file of ``python`` and what its compiled code reaches from
    its globals and closure (names in ``skip`` are bound elsewhere)."""
    if python.__code__ in seen:
        return
    seen.add(python.__code__)
    tokens.add(_source_token(python.__code__))
    names = _global_names(python.__code__)
    values = [(name, python.__globals__[name]) for name in sorted(names - skip)
              if name in python.__globals__]
    cells = zip(python.__code__.co_freevars, python.__closure__ or ())
    values += [(name, cell.cell_contents) for name, cell in cells
               if name not in skip and _filled(cell)]
    modules: set[int] = set()
    for name, value in values:                      # grows by the modules' attributes
        if isinstance(value, types.ModuleType):     # module.helper, module.CONSTANT
            if id(value) not in modules:
                modules.add(id(value))
                values += [(f"{name}.{attribute}", getattr(value, attribute))
                           for attribute in sorted(names) if hasattr(value, attribute)]
            continue
        helper = _compiled_python(value)
        if helper is not None:
            _walk(helper, skip, seen, tokens)
        elif isinstance(value, types.FunctionType):
            # Compiled code calls a plain function only through an @overload, most
            # often written beside it.
            if value.__module__.partition(".")[0] not in _COVERED:
                tokens.add(_source_token(value.__code__))
        elif _frozen(value):
            tokens.add(f"global:{python.__module__}.{name}={_token(value)}")


def function_dependencies(python: types.FunctionType, skip: frozenset = frozenset()
                          ) -> frozenset[str]:
    """Tokens of what the compiled code of ``python`` depends on: its file, the files of
    the compiled helpers it calls, recursively, and the constant globals they read."""
    key = (python, skip)
    if key not in _dependencies:
        tokens: set[str] = set()
        _walk(python, skip, set(), tokens)
        _dependencies[key] = frozenset(tokens)
    return _dependencies[key]


def template_dependencies(template: types.ModuleType) -> frozenset[str]:
    """Tokens of what a template's compiled code depends on besides its own text: every
    compiled function among its globals (its own and those it imports) walked as in
    ``function_dependencies``, and its constant globals."""
    key = (template.__name__, template.__file__)
    if key not in _dependencies:
        tokens: set[str] = set()
        seen: set = set()
        for name, value in sorted(vars(template).items()):
            if name.startswith("__"):
                continue
            python = _compiled_python(value)
            if python is not None:
                _walk(python, frozenset(), seen, tokens)
            elif _frozen(value):
                tokens.add(f"global:{template.__name__}.{name}={_token(value)}")
        _dependencies[key] = frozenset(tokens)
    return _dependencies[key]


def _file_hash(path: str) -> str:
    if path not in _file_hashes:
        _file_hashes[path] = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    return _file_hashes[path]


def _token_parts(tokens) -> list[str]:
    parts = []
    for token in sorted(tokens):
        parts.append(token)
        if not token.startswith(_TOKENS):
            parts.append(_file_hash(token))
    return parts


def _digest(template: types.ModuleType, source: str, bindings: dict[str, Any],
            constants: dict[str, Any], key: tuple) -> str:
    parts = [numba.__version__, sys.version, source]
    parts += _token_parts(template_dependencies(template) - {template.__file__})
    for name in sorted(bindings):
        parts.append(name)
        parts += _token_parts(bindings[name].__sources__)
    parts += [f"{name}={_token(constants[name])}" for name in sorted(constants)]
    parts.append(repr(key))
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()[:20]


def key_files(template: types.ModuleType, bindings: dict[str, Namespace]) -> frozenset[str]:
    """The source files whose text is in the key of ``template`` specialised for
    ``bindings`` (an edit of any of them, and of no other, gives a new key)."""
    tokens = template_dependencies(template).union(
        *(namespace.__sources__ for namespace in bindings.values()))
    return frozenset({template.__file__} | {t for t in tokens if not t.startswith(_TOKENS)})


def _token(value: Any) -> str:
    """A constant's exact identity: numpy's repr rounds and abbreviates arrays."""
    if isinstance(value, np.ndarray):
        return f"array({value.dtype.str}, {value.shape}, {value.tobytes().hex()})"
    return repr(value)


def _write_once(path: Path, text: str) -> None:
    if path.exists() and path.read_text() == text:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(handle, "w") as stream:
        stream.write(text)
    os.replace(temporary, path)


def specialise(template: types.ModuleType, bindings: dict[str, Namespace],
               constants: dict[str, Any] | None = None, key: tuple = ()) -> types.ModuleType:
    """The template module compiled for these bindings and constants.

    Returns a module object holding the template's functions; the first call of each
    compiles it (or loads it from the disk cache). Memoised within the process.
    """
    compiles_parallel()  # a bad SPHFV_PARALLEL is refused before anything compiles
    constants = dict(constants or {})
    # Read once: the text hashed is the text copied.
    source = Path(template.__file__).read_text()
    digest = _digest(template, source, bindings, constants, key)
    stem = template.__name__.rsplit(".", 1)[-1]
    module_name = f"sphfv_specialised.{stem}_{digest}"
    if module_name in _modules:
        return _modules[module_name]
    header = (f"# Generated by sphfv.core.specialise from {template.__name__}; do not edit.\n"
              f"# bindings: {sorted(bindings)}; constants: {sorted(constants)}\n")
    path = trusted_directory() / "specialised" / f"{stem}_{digest}.py"
    _write_once(path, header + source)
    spec = importlib.util.spec_from_file_location(module_name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    spec.loader.exec_module(module)
    for name, value in {**bindings, **constants}.items():
        setattr(module, name, value)
    module.__key_files__ = key_files(template, bindings)
    _modules[module_name] = module
    return module
