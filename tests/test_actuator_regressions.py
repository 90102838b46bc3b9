"""Issue 32's accepted files that broke the build, each built through every stage (issue 32).

``fold_gap`` stopped make all in fold_curves (a NaN inside a bracketed
root search); ``many_families`` built in 186 s before the continuation was
capped. Each is built in process, on the smaller experiment of
tests/actuator_space.py's REGRESSION (the full files are built by
``tests/actuator_space.py build``), and held to every check of
tests/test_actuator_space.py that takes a build: the same functions, run
on these builds. They are a module of their own, named to be collected
first, so that pytest-xdist (one module to a worker) runs them beside that
module's builds, at the start, not after the rest.
"""

import inspect

import actuator_space
import pytest
import test_actuator_space

CASES = [f"regression:{name}" for name in actuator_space.ISSUE_FILES]


@pytest.fixture(scope="module")
def in_process(tmp_path_factory, findings):
    return test_actuator_space.build_in_process(CASES, tmp_path_factory, findings)


@pytest.fixture(scope="module", params=CASES)
def built(request, in_process):
    return in_process[request.param]


# every check of a build, by the name it has there
for _name, _check in inspect.getmembers(test_actuator_space, inspect.isfunction):
    if _name.startswith("test_") and next(iter(inspect.signature(_check).parameters), None) == "built":
        globals()[_name] = _check
