"""The examples in dubtour's docstrings run, from the package as it is installed.

pytest's own doctest collection would import ``src/dubtour`` as files, beside the installed
package and without its compiled core; here every module is imported by name (so from the
installed package, core included) and its docstring examples are run by doctest.
"""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import dubtour

MODULES = sorted(m.name for m in pkgutil.walk_packages(dubtour.__path__, "dubtour.")
                 if not m.name.split(".")[-1].startswith("_"))


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(module, name):
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"


def test_the_public_api_has_examples():
    """Every public function and class exported at the top level shows how it is called."""
    def is_error(obj):
        return isinstance(obj, type) and issubclass(obj, BaseException)

    missing = [n for n in dubtour.__all__
               if callable(obj := getattr(dubtour, n)) and not is_error(obj)
               and ">>>" not in (obj.__doc__ or "")]
    assert not missing, f"no docstring example: {missing}"
