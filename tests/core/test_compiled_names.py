"""A plugin's compiled function with an undefined name, a call of a function its bound
namespaces do not hold, or a call with the wrong number of arguments is refused when
its namespace is built (at composition), naming the function's file and line, instead
of failing at the first step against a generated module."""

import textwrap

import pytest
from numba import njit

from sphfv.core.errors import PluginError
from sphfv.core.specialise import namespace


def two(a, b):
    return a + b


@pytest.fixture(scope="module")
def equation():
    return namespace("equation", {"two": njit(two)})


def plugin_function(tmp_path, body: str):
    """A compiled function ``f(x)`` written to a file of its own (as a plugin's is)."""
    path = tmp_path / "plugin_module.py"
    path.write_text("from numba import njit\n\n\n@njit\ndef f(x):\n"
                    + textwrap.indent(textwrap.dedent(body), "    "))
    scope = {}
    exec(compile(path.read_text(), str(path), "exec"), scope)
    return scope["f"], path


def test_a_correct_function_builds_its_namespace(tmp_path, equation):
    f, _ = plugin_function(tmp_path, "return equation.two(x, min(x, 1.0))\n")
    assert namespace("solver", {"f": f}, equation=equation).f.py_func.__name__ == "f"


def test_an_undefined_name_is_refused_with_the_plugins_file_and_line(tmp_path, equation):
    f, path = plugin_function(tmp_path, "y = 2.0 * x\nreturn y + spead\n")
    with pytest.raises(PluginError, match=rf"f \({path}, line 7\) reads the undefined "
                                          r"name 'spead'"):
        namespace("solver", {"f": f}, equation=equation)


def test_a_function_the_bound_namespace_lacks_is_refused_with_what_it_has(tmp_path, equation):
    f, path = plugin_function(tmp_path, "return equation.tw0(x, x)\n")
    with pytest.raises(PluginError, match=rf"f \({path}, line 6\) calls equation.tw0, "
                                          r"which equation does not provide \(it has: two\)"):
        namespace("solver", {"f": f}, equation=equation)


def test_a_call_with_the_wrong_number_of_arguments_is_refused(tmp_path, equation):
    f, path = plugin_function(tmp_path, "z = x\nreturn equation.two(\n    x, z, z)\n")
    with pytest.raises(PluginError, match=rf"f \({path}, line 7\) calls equation.two with 3 "
                                          r"arguments; it takes 2"):
        namespace("solver", {"f": f}, equation=equation)
