"""plan --terms auto / --starts: the table is printed and saved; bad values exit 2 in one line."""

import json

import pytest

from planner.cli import main

EXAMPLE1 = ["plan", "two-link", "--q0", "0", "30", "--qf", "120", "60", "--degrees", "--tf", "1"]


def test_terms_auto_prints_the_table_of_j_per_k(capsys, tmp_path):
    code = main([*EXAMPLE1, "--terms", "auto", "--max-terms", "4", "--out", str(tmp_path / "p.json")])
    out = capsys.readouterr().out
    assert code == 0
    assert "terms=auto:" in out
    rows = [line.split() for line in out.splitlines() if line.strip().split(" ")[0] in {"1", "2", "3", "4"}]
    assert [r[0] for r in rows] == ["1", "2", "3", "4"]
    assert float(rows[0][1]) == pytest.approx(102.52, abs=0.01)
    assert float(rows[1][1]) == pytest.approx(97.486, abs=0.001)  # the dense-grid integral
    saved = json.loads((tmp_path / "p.json").read_text())
    assert [r["terms"] for r in saved["cost_by_terms"]] == [1, 2, 3, 4]
    assert saved["parameters"]["terms"] == 4


def test_json_summary_carries_the_table_and_the_starts(capsys):
    code = main([*EXAMPLE1, "--samples", "31", "--terms", "auto", "--max-terms", "2", "--starts", "3",
                 "--workers", "1", "--json"])  # fmt: skip
    doc = json.loads(capsys.readouterr().out)
    assert code == 0
    assert [r["terms"] for r in doc["cost_by_terms"]] == [1, 2]
    assert [s["index"] for s in doc["starts"]] == [0, 1, 2]
    assert doc["cost"] == min(s["cost"] for s in doc["starts"])
    assert doc["starts_spread"] == pytest.approx(
        max(s["cost"] for s in doc["starts"]) - min(s["cost"] for s in doc["starts"])
    )


@pytest.mark.parametrize(
    ("extra", "text"),
    [
        (("--starts", "0"), "argument --starts: must be a whole number >= 1, got 0"),
        (
            ("--terms", "auto", "--max-terms", "-1"),
            "argument --max-terms: must be a whole number >= 1, got -1",
        ),
        (("--terms", "many"), "argument --terms: must be a whole number >= 0 or 'auto', got 'many'"),
        (("--terms", "auto", "--terms-tol", "-1"), "argument --terms-tol: must be a finite number >= 0"),
        (("--seed", "-2", "--starts", "2"), "argument --seed: must be a whole number >= 0, got -2"),
        (("--max-terms", "4"), "--max-terms and --terms-tol need --terms auto"),
        (("--workers", "2"), "--workers and --scheduler spread the starts: give --starts N with N > 1"),
        (
            ("--starts", "2", "--scheduler", "tcp://127.0.0.1:9"),
            "no Dask scheduler answered at tcp://127.0.0.1:9",
        ),
        (("--starts", "2", "--scheduler", "127.0.0.1:9"), "must look like tcp://HOST:PORT"),
    ],
)
def test_bad_values_exit_2_with_one_line(capsys, extra, text):
    try:
        code = main([*EXAMPLE1, *extra])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2
    assert text in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_mismatch_refuses_terms_auto(capsys):
    code = main(["mismatch", "two-link", "--q0", "0", "0.5", "--qf", "2", "1", "--neglect", "coriolis",
                 "--terms", "auto"])  # fmt: skip
    assert code == 2 and "--terms auto is for plan" in capsys.readouterr().err
