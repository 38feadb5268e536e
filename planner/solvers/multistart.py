"""Seeded multi-start: the cubic guess plus N - 1 random perturbations, solved in parallel, best kept.

Effort-optimal problems with gravity have many local optima, and one start finds
one of them. Start 0 is the cubic guess; start i >= 1 adds to its Fourier
coefficients draws from ``numpy.random.default_rng(SeedSequence(seed).spawn(N)[i])``,
amplitude ``SPREAD * span_j / k`` for term k of joint j (``span_j`` the joint's
motion, at least ``MIN_SPAN_RAD``), halved until the start keeps the problem's
kinematic limits (position limits, state box, velocity, acceleration and jerk
limits) on a fine grid. The boundary states are untouched (the quintic absorbs
any coefficients).

The starts run on an :class:`~planner.solvers.executor.Executor` (this process,
local worker processes with this process working too, or Dask): start 0 first
(here, while the worker processes boot), then the others with an iteration budget
of ``BUDGET_FACTOR`` x start 0's iterations (:func:`start_budget`); a start the
budget stopped is finished with the full limit if it is already cheaper than the
best plan (:func:`_resume`), else its row says "max_iterations". The starts sent
while start 0 still runs (on the other workers) get the full limit: one that needed
fewer iterations than the budget is the very run the budget gives (sqp's, slsqp's and
trust-constr's limit only stops a loop), the others run again with the budget
(:func:`_budgeted`). Outcomes come back in start order, every decision is taken on all
of them at once, so the plan kept - the cheapest that succeeded, the lowest index on a
tie - is the same for a given seed whatever the number of workers.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from planner._checks import whole
from planner.exceptions import SolveError
from planner.model.basis import Trajectory
from planner.model.problem import Problem
from planner.model.result import Result, Status
from planner.model.search import StartOutcome
from planner.nlp.program import NLP
from planner.solvers.auto_terms import AutoTerms, SolveOne, solve_auto_terms
from planner.solvers.executor import Executor, Outcome
from planner.solvers.pool import WorkerPool, executor_for
from planner.solvers.rebuild import problem_of

SPREAD = 0.5  # amplitude of the first term, as a fraction of the joint's motion
MIN_SPAN_RAD = 0.5  # a joint that barely moves is still perturbed by this much motion [rad]
SHRINK_STEPS = 12  # halvings tried before a start falls back to the cubic guess
GRID_POINTS = 201  # where a perturbed start's kinematic limits are checked
BUDGET_FACTOR = 2  # a perturbed start gets this many times the cubic start's iterations ...
MIN_BUDGET = 20  # ... and at least this many
LIMIT_FLOOR = 500  # default maxiter of sqp, slsqp, trust-constr (Nelder-Mead: more): never raise a limit
ITERATION_LIMITED = frozenset({"sqp", "slsqp", "trust-constr"})  # maxiter only stops their loops


def check_starts(starts: object) -> int:
    """Number of starts: a whole number >= 1."""
    return int(whole(starts, "starts", 1))


def check_seed(seed: object) -> int:
    """Seed of the perturbations: a whole number >= 0."""
    return int(whole(seed, "seed", 0))


def _within_limits(problem: Problem, traj: Trajectory) -> bool:
    """True if ``traj`` keeps the problem's kinematic limits on a fine grid (torques are not checked)."""
    t = np.linspace(traj.t0, traj.tf, GRID_POINTS)
    q = traj(t)
    lo, hi = np.full(problem.n, -np.inf), np.full(problem.n, np.inf)
    if problem.position_limits:
        lo, hi = problem.robot.lower, problem.robot.upper
    if problem.state_box:
        lo = np.maximum(lo, np.minimum(problem.q0, problem.qf))
        hi = np.minimum(hi, np.maximum(problem.q0, problem.qf))
    if np.any(q < lo - 1e-9) or np.any(q > hi + 1e-9):
        return False
    limits = (problem.velocity_limits, problem.accel_limits, problem.jerk_limits)
    for order, limit in enumerate(limits, start=1):
        if np.any(np.isfinite(limit)) and np.any(np.abs(traj(t, order)) > limit):
            return False
    return True


def perturbed_start(problem: Problem, rng: np.random.Generator) -> np.ndarray:
    """The cubic guess with its Fourier coefficients perturbed by ``rng`` (see the module docstring)."""
    nlp = NLP(problem)
    x = nlp.initial_guess()
    K = problem.terms
    if K == 0:
        return x
    base = nlp.trajectory(x)
    span = np.maximum(np.abs(np.asarray(base.qf) - np.asarray(base.q0)), MIN_SPAN_RAD)
    amplitude = SPREAD * span[:, None] / np.arange(1, K + 1)[None, :]
    da = rng.standard_normal((problem.n, K)) * amplitude
    db = rng.standard_normal((problem.n, K)) * amplitude
    for _ in range(SHRINK_STEPS):
        traj = Trajectory(
            base.t0, base.tf, base.q0, base.qd0, base.qdd0, base.qf, base.qdf, base.qddf,
            base.a + da, base.b + db,
        )  # fmt: skip
        if _within_limits(problem, traj):
            return nlp.pack(traj)
        da, db = da / 2, db / 2
    return x


def start_draws(starts: int, seed: int) -> list[np.random.SeedSequence | None]:
    """The seed of every start's perturbation: None (the cubic guess) first, then SeedSequence children."""
    children = np.random.SeedSequence(check_seed(seed)).spawn(check_starts(starts))
    return [None, *children[1:]]


def start_vectors(problem: Problem, starts: int, seed: int) -> list[np.ndarray | None]:
    """x0 of every start: None (the cubic guess) first, then the seeded perturbations."""
    draws = start_draws(starts, seed)
    return [None if d is None else perturbed_start(problem, np.random.default_rng(d)) for d in draws]


@dataclass(frozen=True)
class StartTask:
    """One start, as run by the caller or a worker.

    The problem travels to another process as its document (``Problem.to_dict``, a
    kB, not the Pinocchio model) and a worker rebuilds it once, however many starts it
    runs, loading each robot once (:mod:`planner.solvers.rebuild`); the caller uses the
    object itself. A perturbed start travels as its seed (``draw``) and whoever runs it
    draws x0 (:func:`perturbed_start`, a millisecond each): the workers start at once
    instead of waiting for the caller to draw every start first.
    """

    problem: Problem | dict
    x0: np.ndarray | None
    solve_one: SolveOne
    auto: AutoTerms | None = None
    options: dict = field(default_factory=dict)
    draw: np.random.SeedSequence | None = None  # x0 is this seed's perturbation of the cubic guess

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        if isinstance(state["problem"], Problem):
            state["problem"] = state["problem"].to_dict()  # 0.4 ms for ur5
        return state


def run_start(task: StartTask) -> Result:
    """Solve one start (terms="auto" if ``task.auto``); runs in the caller or a worker."""
    problem = task.problem
    if isinstance(problem, dict):
        problem = problem_of(problem)
    x0 = task.x0
    if task.draw is not None:  # with terms="auto", the perturbation is of the K = 1 problem
        base = replace(problem, terms=1) if task.auto is not None else problem
        x0 = perturbed_start(base, np.random.default_rng(task.draw))
    if task.auto is not None:
        return solve_auto_terms(problem, task.solve_one, task.auto, x0=x0, **task.options)
    return task.solve_one(problem, x0=x0, **task.options)


def start_budget(first: Outcome, options: dict) -> int | None:
    """maxiter of the perturbed starts: ``BUDGET_FACTOR`` x the cubic start's iterations.

    A start far from its optimum (4x the cubic's iterations on the vertical arm, ending
    in its worst optimum) would otherwise hold a worker for most of the run. The budget
    depends on start 0 alone, so a seed's result is the same for any number of workers;
    None (no budget) when start 0 raised or the budget would not lower the limit.
    """
    if not first.ok:
        return None
    budget = max(MIN_BUDGET, BUDGET_FACTOR * int(first.value.nit))
    return budget if budget < (options.get("maxiter") or LIMIT_FLOOR) else None


def _budgeted(outcome: Outcome, budget: int | None, method: str) -> bool:
    """Whether a start run with the full limit is what the budget gives: fewer iterations than it.

    Nelder-Mead's limit also caps evaluations: its full-limit runs always run again.
    """
    if budget is None:
        return True
    return method in ITERATION_LIMITED and outcome.ok and int(outcome.value.nit) < budget


@dataclass
class _Budget:
    """The perturbed starts' iteration limit, known once start 0 is done (see the module docstring)."""

    options: dict
    auto: AutoTerms | None
    known: bool = False
    limit: int | None = None
    full: list[int] = field(default_factory=list)  # starts sent with the full limit

    def seen(self, outcome: Outcome) -> None:
        """The executor's ``on_outcome``: start 0's outcome sets the budget."""
        if outcome.index == 0:
            self.limit = start_budget(outcome, self.options) if self.auto is None else None
            self.known = True

    def prepare(self, index: int, task: StartTask) -> StartTask:
        """The executor's ``prepare``: the budget on a start sent after start 0 finished."""
        if index == 0:
            return task
        if not self.known:
            self.full.append(index)
            return task
        return replace(task, options=self.capped) if self.limit else task

    @property
    def capped(self) -> dict:
        """The solve options of a budgeted start."""
        return dict(self.options, maxiter=self.limit) if self.limit else self.options


def _resume(executor: Executor, outcomes: list[Outcome], budget: int | None, cubic: StartTask) -> int:
    """Finish, with the full limit, every start the budget stopped that is cheaper than the best plan.

    Such a start could still become the best, so it is not dropped; the others stay
    "max_iterations" (their rows say so). Decided on all starts' outcomes at once, so
    it too is the same for any number of workers. Returns how many were resumed.
    """
    if not budget:
        return 0
    done = [o.value.cost for o in outcomes if o.ok and o.value.success]
    best = min(done) if done else float("inf")
    stopped = [o for o in outcomes[1:] if o.ok and o.value.status == Status.MAX_ITERATIONS]
    again = [o for o in stopped if o.value.cost < best]
    tasks = [replace(cubic, x0=np.asarray(o.value.x, dtype=float)) for o in again]
    for first, later in zip(again, executor.run(run_start, tasks)):
        if later.ok:
            a, b = first.value, later.value
            time_s, nit, nfev = a.solve_time_s + b.solve_time_s, a.nit + b.nit, a.nfev + b.nfev
            merged = replace(b, nit=nit, nfev=nfev, solve_time_s=time_s, initial_cost=a.initial_cost)
            outcomes[first.index] = Outcome(first.index, merged)
    return len(again)


def solve_multistart(
    problem: Problem,
    solve_one: SolveOne,
    starts: int,
    *,
    seed: int = 0,
    workers: int | None = None,
    client: Any = None,
    pool: WorkerPool | None = None,
    auto: AutoTerms | None = None,
    **options,
) -> Result:
    """Best of ``starts`` solves of ``problem``; see the module docstring.

    Args:
        problem: what to plan (with ``auto``, the starts perturb its K = 1 problem).
        solve_one: the single solve, ``solve_one(problem, x0=..., **options)``.
        starts: number of starts N >= 1 (start 0 is the cubic guess).
        seed: seed of the perturbations; the same seed gives the same starts.
        workers: local worker processes (default: all cores; 1: this process).
        client: a ``dask.distributed.Client`` instead of local processes.
        pool: a :class:`~planner.solvers.pool.WorkerPool` kept by the caller instead.
        auto: run ``terms="auto"`` from every start.
        options: passed to every solve (method, maxiter, ...).

    Returns:
        The best start's Result, with ``starts`` (every start's cost, status and
        time), the cubic guess's ``initial_cost`` and the wall time of all starts.
        If no start succeeded, start 0's Result (its status says why).
    """
    n = check_starts(starts)
    runner = executor_for(workers, client, pool, caller=True)
    tasks = [StartTask(problem, None, solve_one, auto, options, draw) for draw in start_draws(n, seed)]
    clock = time.perf_counter()
    method = options.get("method", "sqp")
    with runner as executor:
        plan = _Budget(options, auto)
        # The cubic start first (here, as the pool boots); each start sent once it is done has the
        # budget. An executor that sends every task at once (Dask) gets start 0 alone first.
        first = tasks if executor.lazy else tasks[:1]
        outcomes = executor.run(run_start, first, on_outcome=plan.seen, prepare=plan.prepare)
        outcomes += executor.run(run_start, tasks[len(first) :], prepare=lambda i, t: plan.prepare(i + 1, t))
        outcomes = [replace(o, index=i) for i, o in enumerate(outcomes)]
        budget = plan.limit
        again = [i for i in sorted(plan.full) if not _budgeted(outcomes[i], budget, method)]
        rest = executor.run(run_start, [replace(tasks[i], options=plan.capped) for i in again])
        for o in rest:
            outcomes[again[o.index]] = replace(o, index=again[o.index])
        stopped = sum(1 for o in outcomes[1:] if o.ok and o.value.status == Status.MAX_ITERATIONS)
        resumed = _resume(executor, outcomes, budget, tasks[0])
    wall = time.perf_counter() - clock
    rows = []
    for o in outcomes:
        if o.ok:
            r: Result = o.value
            K, note = r.trajectory.fourier_terms, "" if r.success else r.message
            rows.append(StartOutcome(o.index, float(r.cost), str(r.status), K, r.solve_time_s, note))
        else:
            rows.append(StartOutcome(o.index, float("nan"), "failed", -1, 0.0, o.error or ""))
    good = [o for o in outcomes if o.ok and o.value.success]
    if good:
        best = min(good, key=lambda o: (o.value.cost, o.index))
    elif outcomes[0].ok:
        best = outcomes[0]
    else:
        raise SolveError(f"start 0 (the cubic guess) raised: {outcomes[0].error}", "failed")
    chosen: Result = best.value
    initial = outcomes[0].value.initial_cost if outcomes[0].ok else chosen.initial_cost
    ok = sum(1 for r in rows if r.status == "success")
    note = f"best of {n} starts: start {best.index} ({ok} succeeded, seed {seed})"
    if budget:
        note += (
            f"; the other starts' budget: {budget} iterations ({BUDGET_FACTOR} x the cubic start's, "
            f"at least {MIN_BUDGET}), {stopped} stopped there, {resumed} of them resumed"
        )
    return replace(
        chosen,
        initial_cost=initial,
        message=f"{chosen.message}; {note}",
        solve_time_s=wall,
        starts=tuple(rows),
    )
