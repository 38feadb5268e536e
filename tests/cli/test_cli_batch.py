"""fourier-plan batch: local processes and a Dask LocalCluster give the same files; failures stay rows."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import robots
from planner import Problem
from planner.cli import main
from planner.io import load_result, problem_to_dict

ROOT = Path(__file__).resolve().parents[2]


def _problems(count: int, samples: int = 31) -> list[dict]:
    robot = robots.load("two-link")
    return [
        problem_to_dict(
            Problem(robot, np.deg2rad([0, 30]), np.deg2rad([120 - 10 * i, 60]), tf=1.0, samples=samples)
        )
        for i in range(count)
    ]


@pytest.fixture(scope="module")
def six(tmp_path_factory):
    """Six small problems as JSON lines; the fourth names a robot that does not exist."""
    docs = _problems(6)
    docs[3]["robot"] = "no-such-robot"
    path = tmp_path_factory.mktemp("in") / "moves.jsonl"
    path.write_text("".join(json.dumps(d) + "\n" for d in docs))
    return path


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as c:
        yield c


def _run(capsys, *argv):
    code = main(["batch", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


def _plan_files(out: Path) -> dict[str, dict]:
    """Trajectory documents without their wall-clock time (the only thing that may differ)."""
    docs = {}
    for f in sorted(out.glob("moves-*.json")):
        doc = json.loads(f.read_text())
        doc.pop("solve_time_s")
        docs[f.name] = doc
    return docs


@pytest.fixture(scope="module")
def local_run(six, tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    code = main(["batch", str(six), "--out", str(out), "--workers", "2"])
    return code, out


def test_a_failed_problem_is_one_row_and_exit_1(local_run):
    code, out = local_run
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    statuses = [r["status"] for r in summary["rows"]]
    assert statuses == ["success", "success", "success", "failed", "success", "success"]
    failed = summary["rows"][3]
    assert failed["problem"] == "moves-0004" and failed["file"] is None and failed["cost"] is None
    assert "unknown robot 'no-such-robot'" in failed["message"]
    assert sorted(p.name for p in out.glob("moves-*.json")) == [
        f"moves-{i:04d}.json" for i in (1, 2, 3, 5, 6)
    ]
    costs = [r["cost"] for r in summary["rows"] if r["cost"] is not None]
    assert costs == sorted(costs, reverse=True)  # shorter moves cost less
    assert load_result(out / "moves-0001.json").cost == pytest.approx(costs[0])
    assert summary["complete"] and summary["finished"] == 6 and summary["succeeded"] == 5


def test_the_dask_cluster_writes_identical_files(local_run, six, cluster, tmp_path, capsys):
    code, out, err = _run(capsys, six, "--out", tmp_path, "--scheduler", cluster.scheduler_address)
    assert code == 1 and "1 of 6 problems did not succeed" in err
    assert "moves-0004  failed" in out and "5 of 6 succeeded" in out
    local = _plan_files(local_run[1])
    assert len(local) == 5
    assert _plan_files(tmp_path) == local


def test_the_python_api_runs_on_a_dask_client(cluster):
    from distributed import Client

    import planner

    docs = _problems(2)
    with Client(cluster.scheduler_address) as client:
        items = planner.batch(docs, client=client)
    here = planner.batch(docs, workers=1)
    assert [i.status for i in items] == ["success", "success"]
    assert [i.cost for i in items] == [i.cost for i in here]
    np.testing.assert_array_equal(items[1].result.x, here[1].result.x)


@pytest.mark.parametrize(
    ("extra", "text"),
    [
        (("--workers", "0"), "argument --workers: must be a whole number >= 1, got 0"),
        (("--scheduler", "nowhere"), "scheduler address 'nowhere' must look like tcp://HOST:PORT"),
        (("--scheduler", "tcp://127.0.0.1:9"), "no Dask scheduler answered at tcp://127.0.0.1:9"),
        (("--workers", "2", "--scheduler", "tcp://127.0.0.1:9"), "not both"),
    ],
)
def test_bad_options_are_one_line_and_exit_2(six, tmp_path, capsys, extra, text):
    try:
        code = main(["batch", str(six), "--out", str(tmp_path), *extra])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2
    assert text in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_a_missing_input_is_one_line_and_exit_2(tmp_path, capsys):
    code = main(["batch", str(tmp_path / "missing.jsonl"), "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and "batch input" in err and "does not exist" in err
    assert len(err.strip().splitlines()) == 1


def test_ctrl_c_leaves_complete_files_and_a_summary(tmp_path):
    """A real Ctrl-C to a real batch, sent as soon as its first plan file exists.

    The contract: exit 130, ``summary.json`` says incomplete, the plan files on disk are
    exactly the ones its rows name (writing a file and recording it are one step that
    Ctrl-C waits for, see the next test), each complete, and no temporary file is left.
    At least one plan finished (a file exists) and not all 40 (the signal comes first).
    """
    path = tmp_path / "many.jsonl"
    path.write_text("".join(json.dumps(d) + "\n" for d in _problems(40, samples=101)))
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "planner", "batch", str(path), "--out", str(out), "--workers", "2"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not list(out.glob("many-*.json")):
            time.sleep(0.05)
        assert list(out.glob("many-*.json")), "no plan finished in time"
        proc.send_signal(signal.SIGINT)
        _stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, stderr
    assert "batch interrupted" in stderr and "Traceback" not in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert not summary["complete"] and 1 <= summary["finished"] < 40
    files = sorted(out.glob("many-*.json"))
    assert [f.name for f in files] == sorted(r["file"] for r in summary["rows"] if r["file"])
    for f in files:  # every trajectory file is complete (written atomically)
        assert load_result(f).success
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


def test_ctrl_c_right_after_a_file_is_written_still_lists_it(tmp_path, capsys, monkeypatch):
    """The race that made the test above flaky, made certain: SIGINT lands just as a save ends.

    The real save runs, then this process sends itself a real SIGINT before cmd_batch can
    record the file; the summary must still name it (before the fix it did not).
    """
    from planner.model.result import Result

    path = tmp_path / "few.jsonl"
    path.write_text("".join(json.dumps(d) + "\n" for d in _problems(3)))
    save = Result.save

    def save_then_interrupt(self, target):
        save(self, target)
        os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(Result, "save", save_then_interrupt)
    out = tmp_path / "out"
    code = main(["batch", str(path), "--out", str(out), "--workers", "1"])
    err = capsys.readouterr().err
    assert code == 130 and "batch interrupted: 1 of 3 finished" in err
    summary = json.loads((out / "summary.json").read_text())
    assert [r["file"] for r in summary["rows"]] == ["few-0001.json"]
    assert sorted(p.name for p in out.glob("few-*.json")) == ["few-0001.json"]


def test_a_signal_in_a_held_step_is_delivered_after_it():
    from planner.cli.interrupts import interrupts_held

    steps = []
    with pytest.raises(KeyboardInterrupt), interrupts_held():
        os.kill(os.getpid(), signal.SIGINT)
        steps.append("after the signal")  # still runs: the signal is held
    assert steps == ["after the signal"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # put back


def test_starts_spread_over_the_cluster_give_the_same_plan(cluster):
    from distributed import Client

    import planner
    from planner.model.paper import example1

    problem = example1("unconstrained", samples=31)
    here = planner.solve(problem, starts=4, seed=2, workers=1)
    with Client(cluster.scheduler_address) as client:
        there = planner.solve(problem, starts=4, seed=2, client=client)
    assert [s.cost for s in there.starts] == [s.cost for s in here.starts]
    np.testing.assert_array_equal(there.x, here.x)
