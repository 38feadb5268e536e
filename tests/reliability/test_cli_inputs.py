"""Bad flags of fourier-plan: refused up front, in one line, exit 2, nothing written.

Output paths are all checked before any work (the plan's stdout stays empty: no solve
ran), sizes that would not fit in memory and magnitudes no robot moves are refused
before the NLP is built.
"""

from __future__ import annotations

import os
import re

import pytest

from tests.reliability.helpers import leftovers, one_error_line

PLAN = ("plan", "two-link", "--q0", "0", "0", "--qf", "1", "1", "--samples", "25")


def _plan_refused(run, tmp_path, *args: object) -> str:
    ran = run(*PLAN, *args)
    assert ran.returncode == 2, ran.stderr
    assert ran.stdout == ""  # refused before solving: no summary printed
    assert sorted(p.name for p in tmp_path.iterdir() if p.is_file()) == [] and leftovers(tmp_path) == []
    return one_error_line(ran.stderr)


def test_empty_out_is_refused(run, tmp_path):
    assert _plan_refused(run, tmp_path, "--out", "") == "--out file name is empty; give a file path"


@pytest.mark.parametrize("option", ["--out", "--html", "--save-problem"])
def test_output_into_a_missing_folder_is_refused_before_solving(option, run, tmp_path):
    target = tmp_path / "no" / "such" / ("plan.html" if option == "--html" else "plan.json")
    message = _plan_refused(run, tmp_path, option, target)
    assert message == f"cannot write {option} '{target}': directory '{target.parent}' does not exist"


def test_output_that_is_a_directory_is_refused(run, tmp_path):
    (tmp_path / "out").mkdir()
    message = _plan_refused(run, tmp_path, "--save-problem", tmp_path / "out")
    assert message == f"cannot write --save-problem '{tmp_path / 'out'}': it is a directory; give a file name"
    message = _plan_refused(run, tmp_path, "--out", f"{tmp_path / 'new'}/")
    assert message.endswith("it is a directory; give a file name")


def test_output_below_a_file_is_refused(run, tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "file").write_text("x")
    target = tmp_path / "sub" / "file" / "plan.json"
    ran = run(*PLAN, "--out", target)
    assert ran.returncode == 2 and ran.stdout == ""
    assert (
        one_error_line(ran.stderr) == f"cannot write --out '{target}': '{target.parent}' is not a directory"
    )


def test_output_where_no_file_can_be_created_is_refused(run, tmp_path):
    # /proc takes no new files, whoever asks (root included): the probe finds out before the solve
    message = _plan_refused(run, tmp_path, "--out", "/proc/plan.json")
    assert re.fullmatch(r"cannot write --out '/proc/plan.json': (no file can be created in|no permission "
                        r"to write in) '/proc'.*", message), message  # fmt: skip


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into a read-only folder")
def test_output_into_a_read_only_folder_is_refused(run, tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        message = _plan_refused(run, tmp_path, "--out", folder / "plan.json")
    finally:
        folder.chmod(0o700)
    assert message == f"cannot write --out '{folder / 'plan.json'}': no permission to write in '{folder}'"


def test_two_options_naming_one_file_are_refused(run, tmp_path):
    message = _plan_refused(
        run, tmp_path, "--out", tmp_path / "a.json", "--save-problem", tmp_path / "a.json"
    )
    assert message == f"--out and --save-problem both name '{tmp_path / 'a.json'}'; give two files"


def test_plot_and_replay_outputs_are_checked_before_reading(run, files, tmp_path):
    ran = run("plot", files / "plan.json", "--out", tmp_path / "none" / "fig.png")
    assert ran.returncode == 2
    missing = tmp_path / "none"
    expected = f"cannot write --out '{missing / 'fig.png'}': directory '{missing}' does not exist"
    assert one_error_line(ran.stderr) == expected
    ran = run("plot", files / "plan.json", "--out", "")
    assert ran.returncode == 2 and one_error_line(ran.stderr) == "--out file name is empty; give a file path"
    ran = run("replay", tmp_path / "missing.json", "--html", tmp_path / "none" / "r.html")
    assert ran.returncode == 2 and "directory" in one_error_line(ran.stderr)  # the path, before the file
    ran = run("plot", files / "plan.json", "--out", tmp_path / "fig.png", "--dpi", "0")
    assert ran.returncode == 2
    assert one_error_line(ran.stderr) == "dpi must be a whole number of dots per inch in 10..1200, got 0"
    assert list(tmp_path.iterdir()) == []


def test_mismatch_out_is_checked_first(run, tmp_path):
    ran = run("mismatch", *PLAN[1:], "--neglect", "gravity", "--out", tmp_path / "x" / "m.json")
    assert ran.returncode == 2 and ran.stdout == ""
    assert "directory" in one_error_line(ran.stderr)


@pytest.mark.parametrize(
    "args, pattern",
    [
        # So many terms are refused first by the sample-resolution rule, then by memory.
        (["--terms", "100000000"], r"terms K = 100000000 needs samples >= 800000009 .*"),
        (["--terms", "100000000", "--samples", "800000009"],
         r"100000000 terms x 800000009 samples x check_factor 10 x 2 joints would need "
         r"about [0-9.e+]+ GB of memory; this machine has [0-9.e+]+ GB: use fewer terms or samples"),
        (["--samples", "100000001"], r"2 terms x 100000001 samples x check_factor 10 x 2 joints would need "
                                      r"about .* GB of memory; .*"),
    ],
)  # fmt: skip
def test_a_problem_too_large_for_memory_is_refused(args, pattern, run, tmp_path):
    ran = run(*PLAN[:-2], *args)  # the last --samples gives way to the test's
    assert ran.returncode == 2 and ran.stdout == ""
    assert re.fullmatch(pattern, one_error_line(ran.stderr)), ran.stderr


@pytest.mark.parametrize(
    "args, message",
    [
        (["--q0", "1e308", "0"], "q0[0] = 1e+308 rad for joint 'joint1' is too large: give values within "
                                 "+-1e+06 rad"),
        (["--qd0", "0,-1e200"], "qd0[1] = -1e+200 rad/s for joint 'joint2' is too large: give values "
                                   "within +-1e+06 rad/s"),
        (["--tf", "1e-300"], "tf = 1e-300 s gives a motion of 1e-300 s; durations tf - t0 must lie within "
                             "[1e-06, 1e+06] s"),
        (["--tf", "1e300"], "tf = 1e+300 s gives a motion of 1e+300 s; durations tf - t0 must lie within "
                            "[1e-06, 1e+06] s"),
    ],
)  # fmt: skip
def test_magnitudes_no_robot_moves_are_refused(args, message, run, recwarn):
    ran = run(*PLAN, *args)  # a later --q0 overrides the first
    assert ran.returncode == 2 and ran.stdout == ""
    assert one_error_line(ran.stderr) == message  # one line: no RuntimeWarning about x0 before it
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


@pytest.mark.parametrize(
    "args, message",
    [
        (["plan", "--bogus"], "the following arguments are required: robot"),
        ([*PLAN, "--bogus"], "unrecognized arguments: --bogus"),
        ([*PLAN, "--time-limit", "soon"], "argument --time-limit: must be a number of seconds > 0"),
        (["plot", "plan.json"], "the following arguments are required: --out"),
        (["frobnicate"], "argument command: invalid choice: 'frobnicate' (choose from "),
    ],
)
def test_usage_errors_read_like_the_commands_own(args, message, run):
    """argparse's errors, in a subcommand too: one 'fourier-plan: error: ...' line, exit 2."""
    ran = run(*args)
    assert ran.returncode == 2 and ran.stdout == ""
    assert one_error_line(ran.stderr).startswith(message)
