"""``terms="auto"``: add Fourier terms one at a time until J stops improving (paper, section 5).

Start at K = 1; solve; append one term per joint with zero coefficients to the
solution (the same trajectory, so the same J: the K plan is the K + 1 solve's x0, which
grows it so; its certification points are not kept, they would pile up over the K) and
re-optimise EVERY coefficient from there (the paper: earlier terms must not be frozen, a
truncated series is optimal only in the mean-square sense); stop when J decreased by less than
``tol`` relative to the previous K, or at ``max_terms``. Each K is one ordinary
certified solve, so the constraints hold at every K that succeeded. The plan
returned is the cheapest K that succeeded; a K that did not succeed ends the
search (its row says why) and the best earlier plan is returned.

The samples stay the problem's at every K: they define the cost integral and the
constraint grid the user asked for (a Problem cannot tell a chosen 101 from the
default), so K stops at the most terms they resolve, 8 (K + 1) + 1 <= samples
(:mod:`planner.model.resolution`; 101 samples resolve K = 11, above the default
max_terms 8), and the message says so when that is what stopped it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from planner._checks import non_negative, whole
from planner.exceptions import InvalidInputError
from planner.model.problem import Problem
from planner.model.resolution import max_terms_for, min_samples
from planner.model.result import Result
from planner.model.search import TermsStep

DEFAULT_MAX_TERMS = 8
DEFAULT_TERMS_TOL = 1e-4
# sqp's tol while searching, relative to the terms tolerance: at 0.1 x 1e-4, Example 1's J at each K
# is within 2e-6 (relative) of its converged value, 50x below the decrease that stops the search.
SEARCH_FACTOR = 0.1

DEFAULT_TOL = 1e-10  # sqp's default tol: nothing looser to search with below it

SolveOne = Callable[..., Result]  # solve_one(problem, x0=None, **options) -> Result


@dataclass(frozen=True)
class AutoTerms:
    """Settings of ``terms="auto"``: at most ``max_terms`` terms, stop below ``tol`` relative decrease."""

    max_terms: int = DEFAULT_MAX_TERMS
    tol: float = DEFAULT_TERMS_TOL

    def __post_init__(self) -> None:
        object.__setattr__(self, "max_terms", whole(self.max_terms, "max_terms", 1))
        object.__setattr__(self, "tol", non_negative(self.tol, "terms_tol"))


def predicted_decrease(decreases: list[float]) -> float:
    """The next relative decrease of J if the last two decay geometrically (at most the last)."""
    a, b = decreases[-2], decreases[-1]
    if not (a > 0 and b > 0):
        return b
    return b * min(b / a, 1.0)


def solve_auto_terms(
    problem: Problem,
    solve_one: SolveOne,
    auto: AutoTerms | None = None,
    *,
    x0: np.ndarray | None = None,
    **options,
) -> Result:
    """The plan of the first K in 1..max_terms after which J stops improving; see the module docstring.

    Args:
        problem: what to plan; its ``terms`` is ignored (K runs from 1).
        solve_one: the single solve, ``solve_one(problem, x0=..., **options)``.
        auto: the stopping rule (default ``AutoTerms()``: 8 terms, 1e-4).
        x0: start of the K = 1 solve (default: the cubic guess).
        options: passed to every ``solve_one`` call (method, maxiter, ...).

    Returns:
        The chosen K's Result with ``cost_by_terms`` (one row per K tried), the
        cubic guess's ``initial_cost`` (that of ``x0`` if given), and the time,
        iterations and evaluations of all the solves.
    """
    auto = AutoTerms() if auto is None else auto
    top = min(auto.max_terms, max_terms_for(problem.samples))
    if top < 1:
        raise InvalidInputError(
            f"terms='auto' needs samples >= {min_samples(1)} (one Fourier term), "
            f"got samples = {problem.samples}"
        )
    rows: list[TermsStep] = []
    best: Result | None = None
    first: Result | None = None
    previous: Result | None = None
    reason = f"reached max_terms = {auto.max_terms}"
    if top < auto.max_terms:
        reason = f"samples = {problem.samples} resolve at most K = {top} (samples >= 8 (K + 1) + 1)"
    nit = nfev = 0
    elapsed = 0.0
    # With sqp's default tolerance, the K compared are solved to SEARCH_FACTOR x tol and the one
    # kept is then polished at the default (Example 1: 41 -> 23 + 5 iterations, the same J to 1e-10).
    # A K that J's geometric decay predicts to be the last is solved at the default directly,
    # and needs no polish when it is (Example 1: K = 7 from the decreases at K = 5 and 6).
    loose = SEARCH_FACTOR * auto.tol
    polish = options.get("method", "sqp") == "sqp" and options.get("tol") is None and loose > DEFAULT_TOL
    searching = dict(options, tol=loose) if polish else options
    decreases: list[float] = []
    converged: set[int] = set()  # the K solved at the default tolerance
    for K in range(1, top + 1):
        pk = problem.with_terms(K)
        start = x0 if previous is None else previous  # grown by one term (solve's x0)
        last = polish and len(decreases) >= 2 and predicted_decrease(decreases) < auto.tol
        res = solve_one(pk, x0=start, **(options if last or not polish else searching))
        if last:
            converged.add(K)
        rows.append(TermsStep(K, float(res.cost), str(res.status), float(res.solve_time_s)))
        nit, nfev, elapsed = nit + res.nit, nfev + res.nfev, elapsed + res.solve_time_s
        first = res if first is None else first
        if not res.success:
            reason = f"K = {K} ended {res.status}"
            break
        if best is None or res.cost < best.cost:
            best = res
        if previous is not None:
            decrease = (previous.cost - res.cost) / max(abs(previous.cost), 1e-300)
            decreases.append(decrease)
            if decrease < auto.tol:
                reason = f"J fell by {decrease:.2g} (relative) from K = {K - 1} to {K}, below {auto.tol:g}"
                break
        previous = res
    chosen = best if best is not None else first
    K = chosen.trajectory.fourier_terms
    if polish and chosen.success and K not in converged:
        polished = solve_one(problem.with_terms(K), x0=chosen, **options)
        nit, nfev, elapsed = nit + polished.nit, nfev + polished.nfev, elapsed + polished.solve_time_s
        if polished.success and polished.cost <= chosen.cost + 1e-9 * abs(chosen.cost):
            spent = rows[K - 1].solve_time_s + polished.solve_time_s
            rows[K - 1] = TermsStep(K, float(polished.cost), str(polished.status), spent)
            chosen = replace(polished, initial_cost=chosen.initial_cost)
    message = f"{chosen.message}; terms=auto: K = {K} of 1..{rows[-1].terms} ({reason})"
    return replace(
        chosen,
        initial_cost=first.initial_cost,
        message=message,
        nit=nit,
        nfev=nfev,
        solve_time_s=elapsed,
        cost_by_terms=tuple(rows),
    )
