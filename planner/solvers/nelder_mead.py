"""Back-end "nelder-mead": the paper's simplex search, constraints as quadratic penalties.

Derivative-free, for comparison with the paper: the cost is scaled to 1 at the guess and
every squared violation (inequality rows, equality residuals) is weighted PENALTY_WEIGHT.
"""

from __future__ import annotations

import numpy as np

from planner.model.result import Status
from planner.solvers.common import needs_dynamics
from planner.solvers.outcome import Options, Outcome, Round

PENALTY_WEIGHT = 1e4  # weight of squared violations, cost scaled to 1 at the guess
STATUS = {0: Status.SUCCESS, 1: Status.MAX_ITERATIONS, 2: Status.MAX_ITERATIONS}


def status_of(code: int) -> Status:
    """Nelder-Mead's status as a Status (anything unlisted is "failed")."""
    return STATUS.get(int(code), Status.FAILED)


def run(rnd: Round, x: np.ndarray, options: Options) -> Outcome:
    """One round from x (no preconditioning: the simplex does not need it)."""
    from scipy.optimize import minimize  # here: the default sqp needs none of scipy.optimize (0.7 s)

    nlp, objective = rnd.nlp, rnd.objective
    dynamics = needs_dynamics(rnd.constraints)

    def penalised(x: np.ndarray) -> float:
        value = objective.value(nlp.evaluate(x, derivatives=False)) * objective.scale
        smp = nlp.evaluate(x, derivatives=False, grid="constraints", dynamics=dynamics)
        for c, a in zip(rnd.constraints, rnd.active, strict=True):
            violation = np.minimum(c.margins(smp, a), 0.0)
            value += PENALTY_WEIGHT * float(violation @ violation)
        if rnd.equalities:
            events = nlp.evaluate(x, derivatives=False, grid="events", dynamics=False)
            for e in rnd.equalities:
                r = e.residuals(events)
                value += PENALTY_WEIGHT * float(r @ r)
        return value

    limit = options.maxiter or 20000
    res = minimize(
        penalised, x, method="Nelder-Mead", bounds=nlp.bounds() if nlp.free_time else None,
        options={"maxiter": limit, "maxfev": 2 * limit, "xatol": 1e-8, "fatol": options.tol or 1e-10,
                 "adaptive": nlp.nx > 10},
    )  # fmt: skip
    return Outcome(np.asarray(res.x, dtype=float), status_of(res.status), str(res.message),
                   int(getattr(res, "nit", 0) or 0), int(getattr(res, "nfev", 0) or 0),
                   code=int(res.status))  # fmt: skip
