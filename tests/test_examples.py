"""Examples run as tests: they must keep working as the README says."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_paper_example1_prints_the_table():
    proc = subprocess.run(
        [sys.executable, "examples/paper_example1.py"], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    rows = {}
    for line in proc.stdout.splitlines():
        match = re.match(r"^(.+?\))\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+(.+)$", line)
        if match:
            rows[match[1]] = (float(match[2]), float(match[3]), match[7])
    assert len(rows) == 4, proc.stdout
    paper, ours, _ = rows["cubic polynomial (tf = 1 s)"]
    assert paper == 387.5 and abs(ours - 387.5) <= 0.1
    for title in ("state constrained", "unconstrained", "free final time"):
        paper, ours, status = next(v for k, v in rows.items() if k.startswith(title))
        assert status == "success" and ours <= paper


def test_readme_python_snippet_runs_as_written(tmp_path):
    text = (ROOT / "README.md").read_text()
    snippet = text.split("```python\n", 1)[1].split("```", 1)[0]
    proc = subprocess.run(
        [sys.executable, "-c", snippet], cwd=tmp_path, capture_output=True, text=True, timeout=300,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    status, cost, initial = proc.stdout.split()
    assert status == "success" and float(cost) < 122.9 and abs(float(initial) - 387.5) < 0.1
    assert (tmp_path / "plan.json").stat().st_mode & 0o044  # readable like any file the user writes


def test_import_planner_keeps_heavy_optional_packages_out():
    heavy = "('matplotlib', 'meshcat', 'playwright')"
    code = f"import sys, planner, robots; print(sorted(m for m in {heavy} if m in sys.modules))"
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"  # plotting and replay are imported where they are used


def test_min_time_benchmark_smoke(tmp_path):
    out = tmp_path / "min_time.json"
    args = ["benchmarks/bench_min_time.py", "--max-terms", "1", "--samples", "51", "--methods", "sqp"]
    args += ["--out", str(out)]
    proc = subprocess.run(
        [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(out.read_text())
    assert [row["terms"] for row in doc["rows"]] == [0, 1] and "platform" in doc["machine"]
    t_star = doc["case"]["exact_min_time_s"]
    assert all(row["status"] == "success" and t_star < row["tf"] < 1.1 * t_star for row in doc["rows"])
