"""Specialisation by source: one compiled module per combination of bound functions, and
a cache key that changes exactly when code that ends up in the machine code changes."""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
from numba import njit

from sphfv.core import pairs, particles
from sphfv.core.specialise import namespace, specialise, template_dependencies


@njit
def double(q, params, w):
    for v in range(q.shape[0]):
        w[v] = 2.0 * q[v]


@njit
def triple(q, params, w):
    for v in range(q.shape[0]):
        w[v] = 3.0 * q[v]


def test_two_bindings_from_one_file_compile_to_two_modules():
    results = []
    for function in (double, triple):
        bound = namespace("equation", {"cons2prim": function, "prim2cons": function})
        module = specialise(particles, {"equation": bound})
        out = np.empty((2, 1))
        module.primitives(np.ones((2, 1)), np.zeros(1), out)
        results.append(out[0, 0])
    assert results == [2.0, 3.0]


def test_the_pair_loop_key_covers_the_scratch_vectors_it_imports():
    files = {Path(token).name for token in template_dependencies(pairs)
             if not token.startswith("global:")}
    assert files == {"pairs.py", "scratch.py"}


# A package written to tmp_path: a template (``compute``) that calls a compiled helper
# from another module and the bound ``equation.f``; the plugin function ``f`` inlines
# ``middle.offset``, which calls ``deep.scale`` as a module attribute; ``unrelated``
# is imported but never called from compiled code.
PACKAGE = {
    "__init__.py": "",
    "helper.py": """
        from numba import njit

        @njit(cache=True)
        def value():
            return 1.0
        """,
    "template.py": """
        from numba import njit

        from tpkg.helper import value

        equation = None

        @njit(cache=True)
        def compute(x):
            return value() + equation.f(x)
        """,
    "deep.py": """
        from numba import njit

        @njit(cache=True)
        def scale():
            return 10.0
        """,
    "middle.py": """
        from numba import njit

        from tpkg import deep

        @njit(cache=True)
        def offset():
            return deep.scale()
        """,
    "plugin.py": """
        from numba import njit

        from tpkg.middle import offset
        from tpkg import unrelated

        @njit(cache=True)
        def f(x):
            return offset() * x
        """,
    "unrelated.py": """
        from numba import njit

        @njit(cache=True)
        def other():
            return 7.0
        """,
}

# What a user's process does: specialise the template, call it once, report.
RUN = """
import json
from sphfv.core.specialise import namespace, specialise
from tpkg import plugin, template
module = specialise(template, {"equation": namespace("equation", {"f": plugin.f})})
result = module.compute(2.0)
stats = module.compute.stats
print(json.dumps({"module": module.__name__, "result": result,
                  "hits": sum(stats.cache_hits.values()),
                  "misses": sum(stats.cache_misses.values())}))
"""


def _package(tmp_path, monkeypatch) -> Path:
    source = tmp_path / "src" / "tpkg"
    source.mkdir(parents=True)
    for name, text in PACKAGE.items():
        (source / name).write_text(textwrap.dedent(text))
    monkeypatch.setenv("SPHFV_CACHE_DIR", str(tmp_path / "sphfv"))
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        [str(tmp_path / "src"), os.environ.get("PYTHONPATH", "")]))
    return source


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new))


def _run() -> dict:
    """A new process, as a user starts one."""
    result = subprocess.run([sys.executable, "-c", RUN], env=os.environ, check=True,
                            capture_output=True, text=True)
    return json.loads(result.stdout.strip().splitlines()[-1])


def _cache_files(tmp_path) -> set[Path]:
    return {path for path in tmp_path.rglob("*") if path.suffix in (".nbi", ".nbc")}


def test_editing_a_helper_the_template_imports_recompiles_with_the_new_code(
        tmp_path, monkeypatch):
    source = _package(tmp_path, monkeypatch)
    first = _run()
    assert first["result"] == 1.0 + 10.0 * 2.0
    _edit(source / "helper.py", "return 1.0", "return 5.0")
    second = _run()
    assert second["module"] != first["module"]
    assert second["result"] == 5.0 + 10.0 * 2.0
    assert second["misses"] == 1 and second["hits"] == 0


def test_unchanged_sources_load_the_same_module_from_the_cache(tmp_path, monkeypatch):
    _package(tmp_path, monkeypatch)
    first = _run()
    assert first["misses"] == 1 and first["hits"] == 0
    files = _cache_files(tmp_path)
    generated = set((tmp_path / "sphfv" / "specialised").glob("*.py"))
    second = _run()
    assert second == {**first, "hits": 1, "misses": 0}
    assert _cache_files(tmp_path) == files
    assert set((tmp_path / "sphfv" / "specialised").glob("*.py")) == generated


def test_editing_a_bound_function_or_a_helper_it_reaches_recompiles(tmp_path, monkeypatch):
    source = _package(tmp_path, monkeypatch)
    first = _run()
    _edit(source / "plugin.py", "offset() * x", "offset() * x + 1.0")
    second = _run()
    assert second["module"] != first["module"]
    assert second["result"] == 1.0 + 10.0 * 2.0 + 1.0
    # Two steps away: plugin.f inlines middle.offset, which calls deep.scale.
    _edit(source / "deep.py", "return 10.0", "return 100.0")
    third = _run()
    assert third["module"] not in (first["module"], second["module"])
    assert third["result"] == 1.0 + 100.0 * 2.0 + 1.0


def test_editing_a_file_no_compiled_code_reaches_keeps_the_cache(tmp_path, monkeypatch):
    source = _package(tmp_path, monkeypatch)
    first = _run()
    # Imported by the plugin's module, never called from compiled code.
    _edit(source / "unrelated.py", "return 7.0", "return 8.0")
    second = _run()
    assert second == {**first, "hits": 1, "misses": 0}
