"""Executors: results in submission order, a task's error or its worker's death stays its own."""

import os
import subprocess
import sys

import pytest

from planner import InvalidInputError
from planner.solvers.executor import InProcessExecutor, ProcessExecutor, connect, make_executor
from tests.solvers.executor_tasks import pid_and_square, square_or_fail


def test_a_crashed_worker_fails_only_its_task():
    with ProcessExecutor(2) as ex:
        out = ex.run(square_or_fail, list(range(8)))
    assert [o.index for o in out] == list(range(8))
    assert [o.value for o in out] == [0, 1, 4, None, 16, None, 36, 49]
    assert "worker process running it died" in out[3].error
    assert out[5].error == "ValueError: five is not allowed (got 5)"
    assert [o.ok for o in out].count(False) == 2


def test_the_caller_works_too_and_results_keep_their_order():
    seen = []
    with ProcessExecutor(2, caller=True) as ex:
        assert ex.processes == 1
        first = ex.run(pid_and_square, list(range(12)), on_outcome=lambda o: seen.append(o.index))
        again = ex.run(pid_and_square, [7, 8])  # the same pool serves a second run
    assert [o.index for o in first] == list(range(12)) and sorted(seen) == list(range(12))
    assert [o.value[1] if o.ok else None for o in first] == [i * i if i != 5 else None for i in range(12)]
    assert first[5].error == "ValueError: five is not allowed (got 5)"
    pids = {o.value[0] for o in first if o.ok}
    assert os.getpid() in pids and len(pids) <= 2  # the caller ran some; at most one worker process
    assert [o.value[1] for o in again] == [49, 64]
    assert ex._live is None  # closed: no worker process left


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
