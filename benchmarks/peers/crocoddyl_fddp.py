"""Peer B: Crocoddyl's FDDP (BoxFDDP where torques are limited), run in its own venv.

Run as a script: ``python crocoddyl_fddp.py < case.json > result.json``, or
``python crocoddyl_fddp.py --gravity-check ur5`` to compare its dynamics with ABA. It imports
only numpy, pinocchio and crocoddyl, so it runs in benchmarks/.venv-peers (pin 4.0.0:
crocoddyl 3.2.1's wheel drops gravity with pin 4.1.0, see :func:`gravity_check`).

The problem as Crocoddyl states it: free forward dynamics (ABA) with full torque
actuation, ``intervals`` knots of dt = tf / intervals, RK4 (or Euler) integration,
piecewise-constant torques, running cost dt * 1/2 sum_i w_i tau_i^2 (+ dt * 1/2 a |qdd|^2
with an acceleration weight a), the final state
(qf, qdf) as a heavy terminal cost 1/2 W |x_N - x_f|^2 (FDDP has no equality
constraints), boundary accelerations free by construction. Torque limits are control
bounds (BoxFDDP). Position and velocity limits cannot be bounds in FDDP: they are a
running quadratic-barrier penalty dt * 1/2 B |x - clip(x, lo, hi)|^2 (Crocoddyl's
ActivationModelQuadraticBarrier on the state), as a Crocoddyl user would add them,
so they are soft (the shared evaluator reports what is left).

Input JSON: model (``{"urdf_xml": ...}`` or ``{"example_robot_data": name}``), joints
(planned, the rest locked at ``reference``), x0 and xf as Pinocchio configuration +
velocity, tf, intervals, weights, torque_limit (null = none), terminal_weight,
accel_weight, integrator ("rk4" | "euler"), state_lower/state_upper (position and velocity bounds,
null = none), barrier_weight, nthreads, maxiter, repeats (timed solves after one
warm-up, stopping early once they add up to budget_s), xs_init/us_init, and ``check``
(random q, v, a with RNEA torques from the caller's model, to prove the models agree).
"""

from __future__ import annotations

import json
import statistics
import sys
import time

import crocoddyl
import numpy as np
import pinocchio as pin

BIG = 1e9  # "no bound" for BoxFDDP's control box
CHECK_TOL = 1e-8  # largest |difference| allowed in the dynamics checks (accelerations, torques)


def load_model(spec: dict, joints: list[str], reference: list[float]) -> pin.Model:
    if "urdf_xml" in spec:
        model = pin.buildModelFromXML(spec["urdf_xml"])
    elif "example_robot_data" in spec:
        import example_robot_data

        model = example_robot_data.load(spec["example_robot_data"]).model
    else:
        raise ValueError(f"unknown model spec {sorted(spec)}")
    lock = [j for j in range(1, model.njoints) if model.names[j] not in joints]
    return pin.buildReducedModel(model, lock, np.asarray(reference, dtype=float)) if lock else model


def gravity_check(model: pin.Model, seed: int = 0) -> dict:
    """Crocoddyl's forward dynamics vs Pinocchio's ABA with and without gravity, at a random state."""
    state = crocoddyl.StateMultibody(model)
    actuation = crocoddyl.ActuationModelFull(state)
    dam = crocoddyl.DifferentialActionModelFreeFwdDynamics(
        state, actuation, crocoddyl.CostModelSum(state, actuation.nu)
    )
    data = dam.createData()
    rng = np.random.default_rng(seed)
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    v, u = rng.standard_normal(model.nv), rng.standard_normal(model.nv)
    dam.calc(data, np.concatenate([q, v]), u)
    with_g = pin.aba(model, model.createData(), q, v, u)
    no_g_model = pin.Model(model)
    no_g_model.gravity.linear[:] = 0.0
    without_g = pin.aba(no_g_model, no_g_model.createData(), q, v, u)
    return {
        "gravity": np.asarray(model.gravity.linear).tolist(),
        "max_abs_vs_aba_with_gravity": float(np.abs(data.xout - with_g).max()),
        "max_abs_vs_aba_without_gravity": float(np.abs(data.xout - without_g).max()),
    }


def build(model: pin.Model, case: dict):
    state = crocoddyl.StateMultibody(model)
    actuation = crocoddyl.ActuationModelFull(state)
    nu, dt = actuation.nu, case["tf"] / case["intervals"]
    weights = np.asarray(case["weights"], dtype=float)
    running_costs = crocoddyl.CostModelSum(state, nu)
    effort = crocoddyl.CostModelResidual(
        state, crocoddyl.ActivationModelWeightedQuad(weights), crocoddyl.ResidualModelControl(state, nu)
    )
    running_costs.addCost("effort", effort, 1.0)
    if case.get("accel_weight", 0.0) > 0:  # regulariser dt * 1/2 a |qdd|^2, like the effort's 1/2
        accel = crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelJointAcceleration(state, nu))
        running_costs.addCost("acceleration", accel, float(case["accel_weight"]))
    lower, upper = case.get("state_lower"), case.get("state_upper")
    if lower is not None and any(v is not None for v in lower + upper):
        lo = np.array([-BIG if v is None else float(v) for v in lower])
        hi = np.array([BIG if v is None else float(v) for v in upper])
        barrier = crocoddyl.CostModelResidual(
            state,
            crocoddyl.ActivationModelQuadraticBarrier(crocoddyl.ActivationBounds(lo, hi)),
            crocoddyl.ResidualModelState(state, state.zero(), nu),
        )
        running_costs.addCost("state_limits", barrier, float(case["barrier_weight"]))
    terminal_costs = crocoddyl.CostModelSum(state, nu)
    xf = np.asarray(case["xf"], dtype=float)
    goal = crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelState(state, xf, nu))
    terminal_costs.addCost("goal", goal, float(case["terminal_weight"]))
    running = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, running_costs)
    terminal = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, terminal_costs)
    limit = case.get("torque_limit")
    boxed = limit is not None and any(v is not None for v in limit)
    if boxed:
        ub = np.array([BIG if v is None else float(v) for v in limit])
        running.u_lb, running.u_ub = -ub, ub
    if case.get("integrator", "rk4") == "rk4":
        run_model = crocoddyl.IntegratedActionModelRK(running, crocoddyl.RKType.four, dt)
        end_model = crocoddyl.IntegratedActionModelRK(terminal, crocoddyl.RKType.four, 0.0)
    else:
        run_model = crocoddyl.IntegratedActionModelEuler(running, dt)
        end_model = crocoddyl.IntegratedActionModelEuler(terminal, 0.0)
    x0 = np.asarray(case["x0"], dtype=float)
    problem = crocoddyl.ShootingProblem(x0, [run_model] * case["intervals"], end_model)
    problem.nthreads = int(case.get("nthreads", 1))
    solver = crocoddyl.SolverBoxFDDP(problem) if boxed else crocoddyl.SolverFDDP(problem)
    return solver, boxed


def run(case: dict) -> dict:
    model = load_model(case["model"], case["joints"], case["reference"])
    check = case["check"]
    data = model.createData()
    model_error = max(
        float(
            np.abs(pin.rnea(model, data, np.asarray(q), np.asarray(v), np.asarray(a)) - np.asarray(t)).max()
        )
        for q, v, a, t in zip(check["q"], check["v"], check["a"], check["tau"], strict=True)
    )
    # Both checks come before any timing: a model whose dynamics differ is not timed at all.
    gravity = gravity_check(model)
    versions = {"pinocchio": pin.__version__, "crocoddyl": crocoddyl.__version__, "numpy": np.__version__}
    if gravity["max_abs_vs_aba_with_gravity"] > CHECK_TOL or model_error > CHECK_TOL:
        return {
            "versions": versions,
            "gravity_check": gravity,
            "model_check_max_abs_tau": model_error,
            "invalid": True,
        }
    start = time.perf_counter()
    solver, boxed = build(model, case)
    build_time = time.perf_counter() - start
    xs_init = [np.asarray(x, dtype=float) for x in case["xs_init"]]
    us_init = [np.asarray(u, dtype=float) for u in case["us_init"]]
    times, converged = [], False
    budget = float(case.get("budget_s", np.inf))
    for _ in range(1 + int(case["repeats"])):  # the first is the warm-up
        start = time.perf_counter()
        converged = solver.solve(xs_init, us_init, int(case["maxiter"]), False)
        times.append(time.perf_counter() - start)
        if sum(times[1:]) > budget or times[0] > budget:  # a long warm-up is the measurement
            break
    return {
        "versions": versions,
        "gravity_check": gravity,
        "model_check_max_abs_tau": model_error,
        "solver": "BoxFDDP" if boxed else "FDDP",
        "integrator": case.get("integrator", "rk4"),
        "nthreads": int(case.get("nthreads", 1)),
        "build_time_s": build_time,
        "warmup_time_s": times[0],
        "solve_times_s": times[1:],
        "solve_time_s": statistics.median(times[1:]) if len(times) > 1 else times[0],
        "iterations": int(solver.iter),
        "converged": bool(converged),
        "cost": float(solver.cost),
        "stop": float(solver.stop),
        "xs": np.array(solver.xs).tolist(),
        "us": np.array(solver.us).tolist(),
    }


def main() -> None:
    if len(sys.argv) == 3 and sys.argv[1] == "--gravity-check":  # e.g. --gravity-check ur5
        import example_robot_data

        model = example_robot_data.load(sys.argv[2]).model
        report = {"pinocchio": pin.__version__, "crocoddyl": crocoddyl.__version__, **gravity_check(model)}
        json.dump(report, sys.stdout)
        return
    case = json.load(sys.stdin)
    json.dump(run(case), sys.stdout)


if __name__ == "__main__":
    main()
