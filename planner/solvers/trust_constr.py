"""Back-end "trust-constr": scipy's trust-region interior-point method, exact gradients, whitened variables.

Slower than SLSQP here; kept for problems where SLSQP's line search struggles.
"""

from __future__ import annotations

import numpy as np

from planner.model.result import Status
from planner.solvers.common import Whitened, preconditioner
from planner.solvers.outcome import Options, Outcome, Round

STATUS = {1: Status.SUCCESS, 2: Status.SUCCESS, 0: Status.MAX_ITERATIONS}


def status_of(code: int) -> Status:
    """trust-constr's status as a Status (anything unlisted is "failed")."""
    return STATUS.get(int(code), Status.FAILED)


def run(rnd: Round, x: np.ndarray, options: Options) -> Outcome:
    """One round from x."""
    from scipy.optimize import Bounds, NonlinearConstraint, minimize  # here: sqp needs none (0.7 s)

    P = preconditioner(rnd.nlp, rnd.nlp.evaluate(x), rnd.nlp.problem.weights, rnd.objective.scale)
    w = Whitened(rnd, x, P)
    cons = [NonlinearConstraint(w.ineq, 0.0, np.inf, jac=w.ineq_jac)] if w.fun else []
    if w.efun:
        cons.append(NonlinearConstraint(w.eq, 0.0, 0.0, jac=w.eq_jac))
    lb = [-np.inf if b[0] is None else b[0] for b in w.bounds]
    ub = [np.inf if b[1] is None else b[1] for b in w.bounds]
    res = minimize(
        w.cost, np.zeros(rnd.nlp.nx), jac=True, method="trust-constr", bounds=Bounds(lb, ub),
        constraints=cons, options={"maxiter": options.maxiter or 500, "gtol": options.tol or 1e-9,
                                   "xtol": 1e-12},
    )  # fmt: skip
    return Outcome(w.x(res.x), status_of(res.status), str(res.message), int(res.nit), int(res.nfev),
                   code=int(res.status))  # fmt: skip
