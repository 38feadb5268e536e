"""Back-end "slsqp": scipy SLSQP, exact gradients, whitened variables, restarts on line-search failure.

The variables are whitened by the effort's Gauss-Newton Hessian at the round's start
(:func:`planner.solvers.common.preconditioner`); the NLP is small and dense and its
constraints are smooth inequalities, so SLSQP converges in a few dozen iterations.
"""

from __future__ import annotations

import numpy as np

from planner.model.result import Status
from planner.solvers.common import Whitened, preconditioner
from planner.solvers.outcome import Options, Outcome, Round

LINE_SEARCH_FAILED = 8  # SLSQP: "Positive directional derivative for linesearch"
RESTARTS = 2
STATUS = {0: Status.SUCCESS, 9: Status.MAX_ITERATIONS, 4: Status.INFEASIBLE}


def status_of(code: int) -> Status:
    """SLSQP's exit mode as a Status (anything unlisted is "failed")."""
    return STATUS.get(int(code), Status.FAILED)


def _once(rnd: Round, x: np.ndarray, options: Options, P: np.ndarray) -> Outcome:
    from scipy.optimize import minimize  # here: the default sqp needs none of scipy.optimize (0.7 s)

    w = Whitened(rnd, x, P)
    cons = [{"type": "ineq", "fun": w.ineq, "jac": w.ineq_jac}] if w.fun else []
    if w.efun:
        cons.append({"type": "eq", "fun": w.eq, "jac": w.eq_jac})
    res = minimize(
        w.cost, np.zeros(rnd.nlp.nx), jac=True, method="SLSQP", bounds=w.bounds, constraints=cons,
        options={"maxiter": options.maxiter or 500, "ftol": options.tol or 1e-12},
    )  # fmt: skip
    return Outcome(w.x(res.x), status_of(res.status), str(res.message), int(res.nit), int(res.nfev),
                   code=int(res.status))  # fmt: skip


def run(rnd: Round, x: np.ndarray, options: Options) -> Outcome:
    """One round from x, restarted (at most RESTARTS times) where SLSQP's line search failed.

    SLSQP's quasi-Newton model goes stale on strongly curved constraint sets (a goal plus
    obstacles and limits); restarting from its last point with the whitening refreshed
    there is the standard remedy and usually converges in a few more iterations.
    """
    weights, scale = rnd.nlp.problem.weights, rnd.objective.scale
    res = _once(rnd, x, options, preconditioner(rnd.nlp, rnd.nlp.evaluate(x), weights, scale))
    for _ in range(RESTARTS):
        if res.code != LINE_SEARCH_FAILED or not np.all(np.isfinite(res.x)):
            break
        P = preconditioner(rnd.nlp, rnd.nlp.evaluate(res.x), weights, scale)
        again = _once(rnd, res.x, options, P)
        again.nit, again.nfev = again.nit + res.nit, again.nfev + res.nfev
        res = again
    return res
