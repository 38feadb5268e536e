"""``solve(problem, method=...)``: build the NLP, run a back-end, certify, report.

Methods (the METHODS registry, one module per back-end):
    ``"sqp"`` (default, :mod:`planner.solvers.sqp`): Gauss-Newton SQP, the QP
        subproblems to a dense QP solver over a working set of rows; 20-100x faster than
        slsqp on the arms (benchmarks/bench_solver.py), deterministic.
    ``"slsqp"`` (:mod:`planner.solvers.slsqp`): SLSQP, exact gradients, whitened
        variables; the NLP is small and dense: a few dozen iterations.
    ``"trust-constr"`` (:mod:`planner.solvers.trust_constr`): trust-region interior point.
    ``"nelder-mead"`` (:mod:`planner.solvers.nelder_mead`): the paper's simplex search,
        constraints as quadratic penalties.

Inequality constraints are enforced at the samples and certified on a dense grid
(:mod:`planner.solvers.certify`: ``refine`` rounds of added points, then ``resample``
doublings of the samples). Equality constraints (end-effector goal, via points) are
"eq" constraints at their instants. A plan that fails the check is never "success".
Every solve runs with BLAS on one thread (threadpoolctl): the matrices are small, and
the same input then gives the same trajectory bit for bit whatever
OPENBLAS_NUM_THREADS says.
When the back-end stops at a point that violates a constraint, phase 1
(:mod:`planner.solvers.feasibility`) tells "infeasible" from a feasible restart.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from planner._checks import choice, positive_number, whole
from planner.exceptions import InvalidInputError
from planner.model.problem import Problem
from planner.model.result import Result, Status
from planner.nlp.assembly import problem_constraints, problem_costs, problem_equalities
from planner.nlp.program import NLP
from planner.solvers import kinematic_first, nelder_mead, slsqp, sqp, trust_constr
from planner.solvers.assemble import Timing, result
from planner.solvers.auto_terms import DEFAULT_MAX_TERMS, DEFAULT_TERMS_TOL
from planner.solvers.certify import Backend, refined, violations
from planner.solvers.feasibility import diagnose, least_violation, unmet_equalities
from planner.solvers.necessary import impossible
from planner.solvers.outcome import Options, Outcome, SolveContext
from planner.solvers.pool import WorkerPool
from planner.solvers.workers import one_blas_thread

BACKENDS: dict[str, Backend] = {
    "sqp": sqp.run,
    "slsqp": slsqp.run,
    "trust-constr": trust_constr.run,
    "nelder-mead": nelder_mead.run,
}
METHODS = tuple(BACKENDS)
WORKING_SET = frozenset({"sqp"})  # back-ends that take every row and screen them themselves
TIMED = ("sqp",)  # back-ends that take a callback and a time limit


def solve(
    problem: Problem,
    method: str = "sqp",
    *,
    maxiter: int | None = None,
    tol: float | None = None,
    x0: np.ndarray | Result | None = None,
    refine: int = 10,
    resample: int = 0,
    terms: int | str | None = None,
    max_terms: int = DEFAULT_MAX_TERMS,
    terms_tol: float = DEFAULT_TERMS_TOL,
    starts: int = 1,
    seed: int = 0,
    workers: int | None = None,
    client: Any = None,
    pool: WorkerPool | None = None,
    callback: Callable[[int, float, float, float], None] | None = None,
    time_limit: float | None = None,
) -> Result:
    """Plan the trajectory of ``problem``; never raises for non-convergence or infeasibility.

    Args:
        problem: what to plan.
        method: one of ``METHODS``.
        maxiter: iteration limit per round (default: sqp and slsqp 500, Nelder-Mead 20000).
        tol: convergence tolerance on the scaled cost (default: sqp 1e-10 on the model
            decrease, slsqp 1e-12, Nelder-Mead 1e-10).
        x0: initial decision vector, or a previous Result for the same robot and joints with
            as many Fourier terms or fewer (warm start; missing terms start at 0; with the
            same terms and samples its dense-check points are kept too);
            default the cubic polynomial trajectory (ending at the inverse-kinematics
            solution for an end-effector goal).
        refine: at most this many rounds of dense-grid refinement.
        resample: if the dense check still fails after ``refine`` rounds, re-solve up to
            this many times with the samples doubled (2N - 1), from the last solution.
        terms: a number K instead of ``problem.terms``, or ``"auto"``: from K = 1 add one
            term at a time, every coefficient re-optimised from the last plan, until J falls
            by less than ``terms_tol`` (relative) or K = ``max_terms``; the Result's
            ``cost_by_terms`` is the table (:mod:`planner.solvers.auto_terms`).
        starts: the cubic guess plus ``starts - 1`` perturbations seeded by ``seed``, on
            ``workers`` local processes (default all cores; 1: this process) or the Dask
            cluster of ``client``; the best plan that succeeded is kept, ``Result.starts``
            has every start (:mod:`planner.solvers.multistart`). ``pool``: a
            :class:`planner.WorkerPool` the caller keeps instead of ``workers`` (its
            processes and the robots they loaded serve every call; :mod:`planner.solvers.pool`).
        callback: sqp only: ``callback(iteration, cost, violation, step)`` once per
            iteration, numbered across rounds (and across K with ``terms="auto"``): the
            cost [cost unit] (no regulariser), the worst row violation relative to its
            bound's size, and the largest change of a decision variable. Not with
            ``starts > 1`` or ``client`` (the starts run in other processes).
        time_limit: sqp only: seconds; the solve then stops with status "time_limit"
            and the best point found. With ``terms="auto"`` (one start) the limit
            covers the whole search: the K it interrupts ends it; with ``starts > 1``
            each start's solves get the limit.

    Returns:
        A Result; ``success`` is False, with ``status`` and ``message`` saying why,
        when the solver did not converge, a constraint fails the dense check
        ("constraint_violated"), or the solver stopped at a point that violates a
        constraint ("infeasible", the message names the worst one and by how much).
    """
    options = check_options(method, maxiter, tol, refine, resample, callback, time_limit)
    start = time.perf_counter()
    if terms is not None or starts != 1 or workers is not None or client is not None or pool is not None:
        from planner.solvers.search import search

        one, limit = _searched(start, callback, time_limit, starts, client)
        return search(
            problem, one, terms=terms, max_terms=max_terms, terms_tol=terms_tol, starts=starts, seed=seed,
            workers=workers, client=client, pool=pool, x0=x0, method=method, maxiter=maxiter, tol=tol,
            refine=refine, resample=resample, **limit,
        )  # fmt: skip
    with one_blas_thread():
        return _solve(problem, options, x0, start)


@dataclass
class _InProcess:
    """The single solve of a search run in this process: one deadline, one iteration count for all."""

    deadline: float | None
    callback: Callable[[int, float, float, float], None] | None
    done: int = 0  # iterations reported by the solves so far

    def __call__(self, problem: Problem, **options: Any) -> Result:
        if self.deadline is not None:  # what is left of the limit (a spent one stops after 1 iteration)
            options["time_limit"] = max(self.deadline - time.perf_counter(), 1e-9)
        if self.callback is not None:
            offset, report = self.done, self.callback

            def numbered(iteration: int, cost: float, violation: float, step: float) -> None:
                self.done = max(self.done, offset + iteration)
                report(offset + iteration, cost, violation, step)

            options["callback"] = numbered
        return solve(problem, **options)


def _searched(start: float, callback, time_limit, starts: int, client: Any) -> tuple[Any, dict]:
    """(solve_one, extra options) of a search: in this process the limit covers all its solves."""
    if starts == 1 and client is None:
        deadline = None if time_limit is None else start + time_limit
        return _InProcess(deadline, callback), {}
    if callback is not None:
        raise InvalidInputError(
            "callback is called in this process: not with starts > 1 or a client (the starts run in "
            "other processes); use one start, or no callback"
        )
    return solve, ({} if time_limit is None else {"time_limit": time_limit})  # each start gets the limit


def _solve(problem: Problem, options: Options, x0, start: float) -> Result:
    nlp = NLP(problem)
    costs = problem_costs(problem)
    constraints = problem_constraints(problem)
    equalities = problem_equalities(problem)
    guess = nlp.initial_guess() if x0 is None else warm_start(problem, nlp, x0)
    same_grid = isinstance(x0, Result) and x0.extra.get("samples", problem.samples) == problem.samples
    if same_grid and x0.trajectory.fourier_terms == problem.terms:  # points found for another K would pile up
        points = np.asarray(x0.extra.get("constraint_points", ()), dtype=float)
        if points.size:  # the previous plan's certification points: no need to find them again
            nlp = nlp.with_extra_points(points)
    if guess.shape != (nlp.nx,) or not np.all(np.isfinite(guess)):
        got = f"shape {guess.shape}" if guess.shape != (nlp.nx,) else "non-finite values"
        raise InvalidInputError(f"x0 must be {nlp.nx} finite numbers, got {got}")
    initial = nlp.evaluate(guess)
    initial_cost = sum(c.value(nlp, initial) for c in costs)
    scale = 1.0 / initial_cost if initial_cost > 1e-12 else 1.0
    deadline = None if options.time_limit is None else start + options.time_limit
    reg = sqp.regulariser(nlp, initial, costs) if options.method == "sqp" else None
    ctx = SolveContext(costs, constraints, equalities, options, scale, guess, deadline, reg, cold=x0 is None)
    unmet = None
    never = impossible(problem, constraints)
    if never is None and nlp.free_final and not nlp.final_configuration_guess().converged:
        unmet = unmet_equalities(nlp, equalities, guess)  # IK failed: is the goal reachable at all?
    if never is not None:  # a limit no trajectory of any form keeps: no search needed
        outcome = Outcome(guess, Status.INFEASIBLE, never, diagnosis=never)
    elif unmet is not None:
        outcome = unmet
    elif nlp.nx == 0:  # K = 0 with both boundary accelerations fixed: the quintic is unique
        message = "nothing to optimise: the boundary conditions fix the trajectory"
        outcome = Outcome(guess, Status.SUCCESS, message)
    else:
        outcome, nlp = _solve_certified(nlp, ctx)
    elapsed = time.perf_counter() - start
    return result(problem, nlp, ctx, outcome, Timing(elapsed))


def warm_start(problem: Problem, nlp: NLP, x0: object) -> np.ndarray:
    """The decision vector of ``x0``: an array, or a Result for the same robot, joints and terms."""
    if not isinstance(x0, Result):
        return np.asarray(x0, dtype=float)
    robot = problem.robot.source or problem.robot.name
    if x0.robot != robot or tuple(x0.joints) != tuple(problem.robot.joints):
        raise InvalidInputError(
            f"x0 is a plan for {x0.robot} ({', '.join(x0.joints)}); "
            f"this problem plans {robot} ({', '.join(problem.robot.joints)})"
        )
    tr = x0.trajectory
    terms = tr.fourier_terms
    if terms > problem.terms:
        raise InvalidInputError(
            f"x0 is a plan with {terms} Fourier terms; this problem has {problem.terms} (a plan with "
            "as many terms or fewer can start it)"
        )
    x = np.asarray(x0.x, dtype=float)
    expected = nlp.nx - 2 * tr.n * (problem.terms - terms)
    if x.shape != (expected,):
        raise InvalidInputError(
            f"x0's plan has {x.size} decision variables, this problem {expected} at {terms} terms (other "
            "free boundary accelerations, final configuration or final time)"
        )
    if terms == problem.terms:
        return x
    return nlp.pack(tr.with_terms(problem.terms))  # fewer terms: the same motion (terms="auto" grows so)


def initial_guess(problem: Problem) -> Result:
    """The Result of the initial guess (the cubic, or the quintic the fixed accelerations make), unsolved.

    Its status is "initial_guess"; margins and the dense check are those of the guess.
    """
    nlp = NLP(problem)
    costs = problem_costs(problem)
    ctx = SolveContext(costs, problem_constraints(problem), problem_equalities(problem),
                       Options("initial guess"), 1.0, nlp.initial_guess())  # fmt: skip
    message = "the initial guess, not optimised"
    out = result(problem, nlp, ctx, Outcome(ctx.guess, Status.INITIAL_GUESS, message), Timing(0.0))
    if out.status == Status.CONSTRAINT_VIOLATED:  # keep the status; say what it violates
        out.status, out.message = Status.INITIAL_GUESS, f"{message}; {out.message}"
    return out


def check_options(
    method: str, maxiter: object, tol: object, refine: object, resample: object,
    callback: object = None, time_limit: object = None,
) -> Options:  # fmt: skip
    """The validated Options of ``solve``; InvalidInputError names the first bad one."""
    method = choice(method, "method", METHODS)
    maxiter = whole(maxiter, "maxiter", 1, optional=True)
    tol = None if tol is None else positive_number(tol, "tol")
    if callback is not None and not callable(callback):
        raise InvalidInputError("callback must be callable as callback(iteration, cost, violation, step)")
    limit = None if time_limit is None else positive_number(time_limit, "time_limit")
    if (callback is not None or limit is not None) and method not in TIMED:
        raise InvalidInputError(
            f"callback and time_limit need method {' or '.join(map(repr, TIMED))} (the others report no "
            f"iterations and cannot be stopped), got method {method!r}"
        )
    return Options(
        method, maxiter, tol, whole(refine, "refine", 0), whole(resample, "resample", 0), callback, limit
    )


def _counted(outcome: Outcome, nit: int, nfev: int) -> Outcome:
    """The outcome with the iteration and evaluation counts of the whole solve."""
    outcome.nit, outcome.nfev = nit, nfev
    return outcome


def _solve_certified(nlp: NLP, ctx: SolveContext) -> tuple[Outcome, NLP]:
    """Refined solves (doubling the samples up to ``resample`` times), then phase 1 if they fail."""
    problem, constraints, equalities = nlp.problem, ctx.constraints, ctx.equalities
    backend = BACKENDS[ctx.options.method]
    screened = ctx.options.method not in WORKING_SET
    nit = nfev = 0
    x = ctx.guess
    for round_ in range(ctx.options.resample + 1):
        if round_:
            nlp = NLP(replace(problem, samples=2 * nlp.problem.samples - 1))
        stages = None
        if not round_ and kinematic_first.applies(ctx):  # torque bounds by continuation
            stages, stages_nlp, nit, nfev = kinematic_first.staged(nlp, ctx, backend, screened)
        if stages is not None:
            res, nlp = stages, stages_nlp
        else:
            res, nlp = refined(nlp, ctx, x, backend, screened)
            nit, nfev = nit + res.nit, nfev + res.nfev
        x = np.asarray(res.x, dtype=float)
        if res.status != Status.SUCCESS or not violations(nlp, x, constraints, equalities):
            break
    if res.status == Status.TIME_LIMIT:  # no time for phase 1: the best point found, as it is
        return _counted(res, nit, nfev), nlp
    failed = ctx.options.method != "nelder-mead" and res.status != Status.SUCCESS
    if not (failed and violations(nlp, x, constraints, equalities)):
        return _counted(res, nit, nfev), nlp
    unmet = unmet_equalities(nlp, equalities, ctx.guess)
    if unmet is not None:
        return _counted(unmet, nit + unmet.nit, nfev + unmet.nfev), nlp
    if not constraints:
        return _counted(res, nit, nfev), nlp
    # Phase 1: is there a feasible trajectory at all? Minimise the worst violation.
    least = least_violation(nlp, constraints, ctx)
    nit, nfev = nit + least.nit, nfev + least.nfev
    if least.status == Status.TIME_LIMIT:  # no verdict: the point that violates the constraints least
        return _counted(least, nit, nfev), nlp
    if violations(nlp, least.x, constraints, equalities):
        least.diagnosis, more_nit, more_nfev = diagnose(nlp, ctx, least.x)
        return _counted(least, nit + more_nit, nfev + more_nfev), nlp
    if not np.array_equal(least.x, ctx.guess):  # feasible after all: phase 2 from the feasible point
        res, nlp = refined(nlp, ctx, least.x, backend, screened)
        nit, nfev = nit + res.nit, nfev + res.nfev
        if res.status == Status.SUCCESS or not violations(nlp, res.x, constraints, equalities):
            return _counted(res, nit, nfev), nlp
    # The optimiser lost its way from a feasible start (a degenerate cost, e.g. wrists with
    # almost no inertia: a small accel_weight helps). Return the feasible, unoptimised point.
    least.status = Status.FAILED
    least.message = (
        f"the optimiser failed from a feasible start ({res.message}); the trajectory returned "
        "meets every constraint but is not optimal (a small accel_weight often helps)"
    )
    return _counted(least, nit, nfev), nlp
