"""core/ is the ground floor: every module imports only the standard library, numpy and core,
in YADE's Python (Debian's python3 and numpy) as in the project's environment."""

import os
import pkgutil
import subprocess
import sys

import pytest

import core

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODULES = sorted(m.name for m in pkgutil.iter_modules(core.__path__))
# Debian's python3, the interpreter of the yade launcher (and of core.yadelaunch's runs)
DEBIAN_PYTHON = "/usr/bin/python3"
# numpy is imported first: what it loads itself (its Cython runtime, ...) is numpy's, not core's
PROBE = """
import importlib, json, sys
import numpy
before = set(sys.modules)
for name in sys.argv[1:]:
    importlib.import_module("core." + name)
loaded = {m.split(".")[0] for m in set(sys.modules) - before}
print(json.dumps(sorted(loaded - set(sys.stdlib_module_names) - {"core"})))
"""


def test_core_holds_the_base_modules():
    # the modules every floor imports live here, not in the CLI package
    assert {"contact", "errors", "jsonfile", "schema", "stability", "yadelaunch"} <= set(MODULES)


@pytest.mark.parametrize("python", [sys.executable, DEBIAN_PYTHON], ids=["venv", "debian"])
def test_core_imports_only_stdlib_and_numpy(python):
    if not os.access(python, os.X_OK):
        pytest.skip("%s is not installed" % python)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONHOME", "PYTHONPATH")}
    env["PYTHONPATH"] = REPO
    out = subprocess.run([python, "-c", PROBE] + MODULES, capture_output=True, text=True,
                         env=env, cwd=REPO, check=True).stdout
    assert out.strip() == "[]"
