"""Module-level task functions for the executor tests (worker processes import them by name)."""

import os


def square_or_fail(x: int) -> int:
    """x^2; x == 3 kills its worker process (a real crash), x == 5 raises."""
    if x == 3:
        os._exit(7)
    if x == 5:
        raise ValueError(f"five is not allowed (got {x})")
    return x * x


def pid_and_square(x: int) -> tuple[int, int]:
    """(the process that ran it, x^2) after 20 ms; x == 5 raises."""
    import time

    time.sleep(0.02)
    if x == 5:
        raise ValueError(f"five is not allowed (got {x})")
    return os.getpid(), x * x
