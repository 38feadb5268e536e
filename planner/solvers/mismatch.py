"""Plans a simplified controller can follow: the paper's closed-loop scheme (Figure 9, eq. 18).

A simplified model (some effects neglected, :mod:`planner.dynamics.simplified`) computes the
torques along the planned trajectory theta(t); they drive the full model open loop
(:mod:`planner.dynamics.simulate`) to the actual motion theta*(t). The plan's Fourier
coefficients and free boundary accelerations (same basis and boundary conditions as
:class:`planner.nlp.program.NLP`, whose decision vector is reused) are chosen to minimise

    J = w |theta(tf) - theta*(tf)|^2 + int_{t0}^{tf} |theta - theta*|^2 dt
        [+ w_rf |thetadot(tf) - thetadot*(tf)|^2 + w_r int |thetadot - thetadot*|^2 dt],

w = 100 by default (eq. 18), the error-rate terms optional. J is a sum of squares of
residuals on the sample grid (Simpson weights), so it is solved by
``scipy.optimize.least_squares`` (trust-region reflective, Gauss-Newton steps) on
variables whitened by the plan's own Sobolev metric (:func:`plan_metric`), so a
trust-region step bounds how much the planned motion changes.

Gradients: by default the residual Jacobian comes from forward sensitivity equations
integrated with the state. For S = d(q, qd)/dx,

    d/dt S_q = S_v,   d/dt S_v = dABA/dq S_q + dABA/dv S_v + M^-1 dtau*/dx,
    dtau*/dx = dtau_s/dq dtheta/dx + dtau_s/dqd dthetadot/dx + dtau_s/dqdd dthetaddot/dx,

with ``pinocchio.computeABADerivatives`` for the full model and the simplified model's
exact RNEA-based partials along the plan; S(t0) = 0 since the initial state is fixed.
One augmented integration gives J and its whole Jacobian, about the cost of a few plain
simulations, and its accuracy follows the integration tolerance (with ``"rk4"`` it is
the exact derivative of the discrete RK4 map). ``gradient="finite-difference"`` uses
central differences of the simulated residuals instead (2 nx simulations per Jacobian;
for checking).
"""

from __future__ import annotations

import time

import numpy as np

from planner._checks import real, whole
from planner.dynamics.simplified import SimplifiedDynamics, parse_neglect
from planner.dynamics.simulate import DEFAULT_RK4_STEPS, Simulation, check_integrator, simulate
from planner.exceptions import InvalidInputError
from planner.model.basis import Trajectory
from planner.model.problem import Problem
from planner.model.result import Status
from planner.nlp.assembly import problem_constraints
from planner.solvers.certify import margins as dense_margins
from planner.solvers.certify import violations
from planner.solvers.mismatch_cost import (
    DEFAULT_FINAL_WEIGHT,
    DEFAULT_FTOL,
    DEFAULT_MAXITER,
    DEFAULT_TRACKING_TOL,
    GRADIENTS,
    OPT_ATOL,
    OPT_RTOL,
    MismatchCost,
    TrackingErrors,
)
from planner.solvers.mismatch_objective import MismatchObjective, TargetReachedError, plan_metric
from planner.solvers.mismatch_result import MismatchResult

__all__ = [
    "DEFAULT_FINAL_WEIGHT",
    "GRADIENTS",
    "MismatchCost",
    "MismatchObjective",
    "MismatchResult",
    "TrackingErrors",
    "plan_metric",
    "solve_mismatch",
]


def _status(res) -> tuple[Status, bool]:
    """least_squares' status as (Status, success): > 0 converged, 0 the evaluation limit."""
    if res.status > 0:
        return Status.SUCCESS, True
    if res.status == 0:
        return Status.MAX_ITERATIONS, False
    return Status.FAILED, False


def solve_mismatch(
    problem: Problem,
    neglect: str | list[str] | frozenset[str],
    *,
    cost: MismatchCost | None = None,
    gradient: str = "sensitivity",
    integrator: str = "DOP853",
    rtol: float = OPT_RTOL,
    atol: float = OPT_ATOL,
    report_rtol: float = 1e-9,
    report_atol: float = 1e-11,
    rk4_steps: int = DEFAULT_RK4_STEPS,
    maxiter: int = DEFAULT_MAXITER,
    ftol: float = DEFAULT_FTOL,
    tracking_tol: float = DEFAULT_TRACKING_TOL,
    x0: np.ndarray | None = None,
) -> MismatchResult:
    """Optimise the plan of ``problem`` so the full model follows it under the simplified torques.

    Args:
        problem: boundary conditions, fixed final time, Fourier terms K and samples
            (the residual grid); its effort-related fields are not used.
        neglect: effects the controller's model leaves out (see ``planner.simplified.EFFECTS``).
        cost: eq. (18) weights; default w = 100, no error-rate terms.
        gradient: ``"sensitivity"`` (forward sensitivity equations) or ``"finite-difference"``.
        integrator, rtol, atol, rk4_steps: integration inside the optimisation.
        report_rtol, report_atol: tolerances of the final re-simulations of the cubic
            and optimised plans whose errors are reported.
        maxiter: limit on cost (residual) evaluations, ``least_squares`` max_nfev; each
            is one simulation (with sensitivities), plus 2 nx more per Jacobian with
            finite differences.
        ftol: stop when an iteration lowers J by less than this fraction
            (``least_squares`` ftol).
        tracking_tol: stop as soon as the RMS-equivalent error sqrt(J / T) is below
            this [rad] (0: never); the plan is then tracked as well as needed.
        x0: initial decision vector (NLP layout); default the cubic plan.

    Returns:
        A MismatchResult; non-convergence is ``success=False`` with a status, not an error.
    """
    from scipy.optimize import least_squares  # here: the default path needs none of scipy.optimize

    neglect = parse_neglect(neglect)
    cost = MismatchCost() if cost is None else cost
    if gradient not in GRADIENTS:
        raise InvalidInputError(f"unknown gradient {gradient!r}; allowed: {', '.join(GRADIENTS)}")
    whole(maxiter, "maxiter", 1)
    ftol = real(ftol, "ftol", above=0.0, bound_first=False)
    tracking_tol = real(tracking_tol, "tracking_tol", at_least=0.0, bound_first=False)
    check_integrator(integrator, report_rtol, report_atol, rk4_steps)
    model = SimplifiedDynamics(problem.robot, neglect)
    objective = MismatchObjective(problem, model, cost, integrator, rtol, atol, rk4_steps)
    nlp = objective.nlp
    guess = nlp.initial_guess() if x0 is None else np.asarray(x0, dtype=float)
    if guess.shape != (nlp.nx,) or not np.all(np.isfinite(guess)):
        got = f"shape {guess.shape}" if guess.shape != (nlp.nx,) else "non-finite values"
        raise InvalidInputError(f"x0 must be {nlp.nx} finite numbers, got {got}")
    target = (problem.tf - problem.t0) * tracking_tol**2
    residuals = objective.residuals if gradient == "sensitivity" else objective.plain_residuals
    jacobian = objective.jacobian if gradient == "sensitivity" else objective.finite_difference_jacobian
    evaluations = iterations = 0
    P = plan_metric(nlp, guess)  # x = guess + P u: |du| is the plan's change in [rad s^0.5]

    def jac(u: np.ndarray) -> np.ndarray:
        nonlocal iterations
        iterations += 1
        return jacobian(guess + P @ u) @ P

    def fun(u: np.ndarray) -> np.ndarray:
        nonlocal evaluations
        evaluations += 1
        x = guess + P @ u
        r = residuals(x)
        value = float(r @ r)
        if value <= target:
            raise TargetReachedError(x, value)
        return r

    start = time.perf_counter()
    x = guess
    try:
        if not np.all(np.isfinite(fun(guess))):
            status, success, message = Status.FAILED, False, "the simulation of the initial plan failed"
        else:
            res = least_squares(
                fun, np.zeros(nlp.nx), jac=jac, method="trf", x_scale=1.0,
                ftol=ftol, xtol=1e-12, gtol=1e-12, max_nfev=maxiter,
            )  # fmt: skip
            x = guess + P @ res.x
            status, success = _status(res)
            message = str(res.message)
    except TargetReachedError as reached:
        x, status, success = reached.x, Status.SUCCESS, True
        rms = np.sqrt(reached.cost / (problem.tf - problem.t0))
        message = f"tracking target reached: sqrt(J/T) = {rms:.3g} rad <= {tracking_tol:.3g} rad"
    elapsed = time.perf_counter() - start
    initial_traj, traj = nlp.trajectory(guess), nlp.trajectory(x)

    def report(tr: Trajectory) -> Simulation:
        return simulate(
            problem.robot, tr, model, samples=problem.samples, method=integrator,
            rtol=report_rtol, atol=report_atol, rk4_steps=rk4_steps,
        )  # fmt: skip

    sim0, sim = report(initial_traj), report(traj)
    if not sim.success:
        status, success, message = (
            Status.FAILED,
            False,
            f"simulation of the optimised plan failed: {sim.message}",
        )
    constraints = problem_constraints(problem)  # the shared dense check (the optimisation is unconstrained)
    margins = dense_margins(nlp, x, constraints)
    violated = violations(nlp, x, constraints)
    if violated and success:
        status, success = Status.CONSTRAINT_VIOLATED, False
        message = "; ".join(f"{v.name} violated by {v.amount:.3g}" for v in violated)
    return MismatchResult(
        problem=problem,
        neglect=neglect,
        label=model.label,
        cost=cost,
        x0=guess,
        x=x,
        initial_trajectory=initial_traj,
        trajectory=traj,
        initial_simulation=sim0,
        simulation=sim,
        open_loop=TrackingErrors.of(sim0, cost),
        closed_loop=TrackingErrors.of(sim, cost),
        success=success,
        status=status,
        message=message,
        gradient=gradient,
        nit=iterations,
        nfev=evaluations,
        nsim=objective.nsim,
        solve_time_s=elapsed,
        margins=margins,
    )
