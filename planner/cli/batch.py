"""``fourier-plan batch``: plan many saved problems, one trajectory file each, plus a summary.

Input: a JSON-lines file (one saved problem per line, the format of
``Problem.save``; blank lines skipped) or a directory of saved problem files
(``*.json``, in name order). Output directory: ``<name>.json`` per plan that
succeeded (all plans with ``--accept-unconverged``), each written atomically as
soon as it finishes, and ``summary.json`` (problem, status, cost, time) at the
end or on Ctrl-C. Interrupted, the summary lists exactly the files this run wrote
(writing a file and recording it are one step that Ctrl-C waits for). Exit 0 when
every plan succeeded, 1 otherwise, 130 when interrupted, 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

from planner.cli.search import whole_at_least
from planner.exceptions import InvalidInputError

SUMMARY_FORMAT = "fourier-planner batch summary"
SUMMARY_NAME = "summary.json"
EXIT_OK, EXIT_FAILED, EXIT_INTERRUPTED = 0, 1, 130


def add_batch_parser(sub, methods: tuple[str, ...]) -> None:
    """The ``batch`` subcommand."""
    p = sub.add_parser(
        "batch",
        help="plan many saved problems (JSON lines or a directory) locally or on a Dask cluster",
        description=__doc__.split("\n\n")[1],
    )
    p.add_argument("input", metavar="FILE.jsonl|DIR", help="problems: JSON lines, or a directory of .json")
    p.add_argument("--out", required=True, metavar="DIR", help="where trajectory files and summary.json go")
    p.add_argument(
        "--workers", type=whole_at_least(1), metavar="W", help="local worker processes (default: cores)"
    )
    p.add_argument(
        "--scheduler", metavar="ADDRESS", help="run on the Dask cluster at tcp://HOST:PORT instead"
    )
    p.add_argument("--method", default=methods[0], choices=methods, help=f"solver (default {methods[0]})")
    p.add_argument("--maxiter", type=whole_at_least(1), help="solver iteration limit")
    p.add_argument("--accept-unconverged", action="store_true", help="also write plans that did not succeed")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=cmd_batch)


def read_problems(path: Path) -> tuple[list[str], list[dict | str]]:
    """(names, documents) of the problems in ``path``; a line that is not JSON stands as its message."""
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix == ".json" and p.is_file())
        if not files:
            raise InvalidInputError(f"directory '{path}' has no .json problem files")
        docs: list[dict | str] = []
        for f in files:
            try:
                docs.append(json.loads(f.read_text()))
            except (json.JSONDecodeError, UnicodeDecodeError) as exc:
                docs.append(f"'{f}' is not valid JSON: {exc}")
        return [f.stem for f in files], docs
    if not path.is_file():
        raise InvalidInputError(f"batch input '{path}' does not exist (give a .jsonl file or a directory)")
    names, docs = [], []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        names.append(f"{path.stem}-{number:04d}")
        try:
            docs.append(json.loads(line))
        except json.JSONDecodeError as exc:
            docs.append(f"line {number} of '{path}' is not valid JSON: {exc}")
    if not docs:
        raise InvalidInputError(f"'{path}' has no problems (one saved problem per line)")
    return names, docs


def _output_dir(text: str) -> Path:
    out = Path(text)
    if out.exists() and not out.is_dir():
        raise InvalidInputError(f"--out '{out}' exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    return out


def cmd_batch(args: argparse.Namespace) -> int:
    """Plan every problem of the input; write files as they finish and a summary at the end."""
    from planner._files import write_json_atomic
    from planner.cli.interrupts import interrupts_held
    from planner.solvers.batch import batch_items
    from planner.solvers.dispatch import solve
    from planner.solvers.executor import connect

    if args.scheduler and args.workers:
        raise InvalidInputError("give --workers (local processes) or --scheduler (Dask), not both")
    names, docs = read_problems(Path(args.input))
    out = _output_dir(args.out)
    client = connect(args.scheduler) if args.scheduler else None
    finished: dict[int, object] = {}
    written: dict[int, str] = {}
    bar = _progress(len(docs))
    clock = time.perf_counter()

    def on_item(item) -> None:
        # Writing the file and recording it are one step for Ctrl-C (held until both are done):
        # the summary lists every file on disk, and a file is on disk only once complete.
        with interrupts_held():
            if item.result is not None and (item.success or args.accept_unconverged):
                target = out / f"{item.name}.json"
                item.result.save(target)
                written[item.index] = target.name
            finished[item.index] = item
        bar.update(1)

    interrupted = False
    try:
        workers = None if client else args.workers
        options = {"method": args.method, "maxiter": args.maxiter}
        batch_items(docs, solve, client=client, workers=workers, names=names, on_item=on_item, **options)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
        if client is not None:
            client.close()
    items = [finished[i] for i in sorted(finished)]
    summary = {
        "format": SUMMARY_FORMAT, "input": str(args.input), "complete": not interrupted,
        "problems": len(docs), "finished": len(items),
        "succeeded": sum(1 for it in items if it.success),
        "wall_time_s": time.perf_counter() - clock,
        "rows": [dict(it.to_dict(), file=written.get(it.index)) for it in items],
    }  # fmt: skip
    write_json_atomic(summary, out / SUMMARY_NAME)
    _print_summary(summary, args.json)
    if interrupted:
        print(f"fourier-plan: batch interrupted: {len(items)} of {len(docs)} finished", file=sys.stderr)
        return EXIT_INTERRUPTED
    bad = [row for row in summary["rows"] if row["status"] != "success"]
    if bad:
        print(f"fourier-plan: batch: {len(bad)} of {len(docs)} problems did not succeed", file=sys.stderr)
    return EXIT_FAILED if bad else EXIT_OK


def _progress(total: int):
    """A progress bar on stderr when it is a terminal (tqdm)."""
    from tqdm import tqdm

    return tqdm(total=total, unit="problem", file=sys.stderr, disable=None, dynamic_ncols=True)


def _print_summary(summary: dict, as_json: bool) -> None:
    if as_json:
        print(json.dumps(summary))
        return
    rows = summary["rows"]
    width = max([len("problem")] + [len(r["problem"]) for r in rows])
    print(f"{'problem':<{width}}  {'status':<20s} {'cost':>12s} {'time [s]':>9s}")
    for r in rows:
        cost = "-" if r["cost"] is None or not math.isfinite(r["cost"]) else f"{r['cost']:.6g}"
        line = f"{r['problem']:<{width}}  {r['status']:<20s} {cost:>12s} {r['solve_time_s']:9.3f}"
        if r["status"] == "failed":
            line += f"  {r['message'][:100]}"
        print(line)
    print(
        f"{summary['succeeded']} of {summary['problems']} succeeded, wall time {summary['wall_time_s']:.2f} s"
    )
