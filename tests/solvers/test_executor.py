"""Executors: results in submission order, a task's error or its worker's death stays its own."""

import subprocess
import sys

import pytest

from planner import InvalidInputError
from planner.solvers.executor import InProcessExecutor, ProcessExecutor, connect, make_executor
from tests.solvers.executor_tasks import square_or_fail


def test_a_crashed_worker_fails_only_its_task():
    with ProcessExecutor(2) as ex:
        out = ex.run(square_or_fail, list(range(8)))
    assert [o.index for o in out] == list(range(8))
    assert [o.value for o in out] == [0, 1, 4, None, 16, None, 36, 49]
    assert "worker process running it died" in out[3].error
    assert out[5].error == "ValueError: five is not allowed (got 5)"
    assert [o.ok for o in out].count(False) == 2


def test_in_process_executor_keeps_errors_per_task():
    out = InProcessExecutor().run(square_or_fail, [1, 2, 5, 4])
    assert [o.value for o in out] == [1, 4, None, 16]
    assert out[2].error.startswith("ValueError")


def test_make_executor_chooses_and_validates():
    assert isinstance(make_executor(1), InProcessExecutor)
    assert isinstance(make_executor(2), ProcessExecutor)
    for bad in (0, -1, 1.5, True):
        with pytest.raises(InvalidInputError, match=f"workers must be a whole number >= 1.*got {bad!r}"):
            make_executor(bad)


@pytest.mark.parametrize("address", ["127.0.0.1:8786", "http://127.0.0.1:8786", "tcp://"])
def test_a_malformed_scheduler_address_is_named(address):
    with pytest.raises(InvalidInputError, match="must look like tcp://HOST:PORT"):
        connect(address)


def test_a_scheduler_nobody_runs_is_an_input_error():
    with pytest.raises(
        InvalidInputError, match=r"no Dask scheduler answered at tcp://127.0.0.1:9 within 1 s"
    ):
        connect("tcp://127.0.0.1:9", timeout_s=1.0)


def test_import_planner_loads_no_pool_and_no_dask():
    code = (
        "import sys, planner, robots; planner.solve; planner.Problem; "
        "bad = [m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed', 'tqdm') "
        "or m in ('concurrent.futures.process', 'multiprocessing.pool')]; print(bad)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
