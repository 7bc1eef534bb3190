"""The floors import downward only: no package below the command line imports it, the study's
modules form layers without a circle, and the benchmarks import their shared module as a
package. Read from the source with ast (nothing is imported), so each check takes milliseconds."""

import ast
import os

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BELOW_THE_CLI = ("core", "analysis", "validation", "studies")


def python_files(folder):
    """Paths (relative to the repository) of the .py files under ``folder``."""
    out = []
    for base, _, names in os.walk(os.path.join(REPO, folder)):
        out += [os.path.relpath(os.path.join(base, n), REPO) for n in names if n.endswith(".py")]
    return sorted(out)


def tree(path):
    with open(os.path.join(REPO, path)) as f:
        return ast.parse(f.read(), path)


def imported(node):
    """The module names an Import or ImportFrom node loads (``from a import b``: a and a.b)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
        return [node.module] + ["%s.%s" % (node.module, a.name) for a in node.names]
    return []


def imports(path, inside_functions=None):
    """Modules imported anywhere in ``path``; with inside_functions True (False) only those in
    (outside) a function body."""
    root, nested = tree(path), set()
    for fn in ast.walk(root):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            nested |= {id(n) for n in ast.walk(fn)}
    return {name for node in ast.walk(root)
            if inside_functions is None or (id(node) in nested) == inside_functions
            for name in imported(node)}


@pytest.mark.parametrize("path", [p for folder in BELOW_THE_CLI for p in python_files(folder)])
def test_no_package_below_the_command_line_imports_it(path):
    assert not {m for m in imports(path) if m.split(".")[0] == "fouling"}


def study_module(path):
    return "studies." + os.path.splitext(os.path.basename(path))[0]


STUDIES = [p for p in python_files("studies") if not p.endswith("__init__.py")]


def test_the_study_modules_import_each_other_without_a_circle():
    known = {study_module(p) for p in STUDIES}
    edges = {study_module(p): {m for m in imports(p) if m in known} for p in STUDIES}
    order = []  # topological: a module after everything it imports
    while len(order) < len(edges):
        ready = sorted(m for m in edges if m not in order and edges[m] <= set(order))
        assert ready, "circle among %s" % sorted(set(edges) - set(order))
        order += ready
    assert order.index("studies.runner") == len(order) - 1  # the runner is the top layer


@pytest.mark.parametrize("path", STUDIES)
def test_no_study_module_imports_another_inside_a_function(path):
    assert not {m for m in imports(path, inside_functions=True) if m.startswith("studies")}


def edits_sys_path(path):
    """Whether the code (not its strings: a YADE script text may) changes sys.path."""
    for node in ast.walk(tree(path)):
        if (isinstance(node, ast.Attribute) and node.attr == "path"
                and isinstance(node.value, ast.Name) and node.value.id == "sys"):
            return True
    return False


# Benchmarks run by `yade -x` need their folder on sys.path (YADE runs them as scripts, not as
# modules of a package).
BENCHMARKS = [p for p in python_files("benchmarks") if "yade" not in imports(p)]


def test_every_benchmark_run_in_yade_is_told_apart_from_the_others():
    assert os.path.join("benchmarks", "freezing_steps.py") not in BENCHMARKS
    assert os.path.join("benchmarks", "deposit_levers.py") in BENCHMARKS


@pytest.mark.parametrize("path", BENCHMARKS)
def test_benchmarks_import_as_a_package_without_editing_sys_path(path):
    assert not edits_sys_path(path)
    local = {m for m in imports(path, inside_functions=False)
             if any(os.path.exists(os.path.join(REPO, "benchmarks", m.split(".")[0] + end))
                    for end in (".py", ""))}
    assert not local  # a shared benchmark module is imported as benchmarks.NAME
