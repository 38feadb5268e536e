"""Reading the trajectory file (schema in :mod:`planner.model.result`): every key checked.

Each value goes through :class:`planner.model.document.Document`, so a damaged file (a
missing key, a wrong type, a row of the wrong width, a NaN, tf not after t0) is refused
with one line naming the file, the key and what is allowed, before anything is drawn.
"""

from __future__ import annotations

import numpy as np

from planner.model.basis import Trajectory
from planner.model.document import Document
from planner.model.obstacles import read_obstacle
from planner.model.search import StartOutcome, TermsStep

WHAT = "trajectory file"
BOUNDARY = ("q0", "qd0", "qdd0", "qf", "qdf", "qddf")
SAMPLED = ("q", "qd", "qdd", "tau")


def _per_joint(joints: tuple[str, ...]) -> str:
    return f" (one per joint: {', '.join(joints)})"


def read_trajectory(doc: Document) -> Trajectory:
    """The closed-form Trajectory: joints, t0 < tf [s] and the parameters (terms K, n and n x K)."""
    joints = doc.names("joints", "joint names")
    n, note = len(joints), _per_joint(joints)
    t0 = doc.number("t0", unit=" [s]")
    tf = doc.number("tf", above=t0, bound=f" > t0 = {t0:g}", unit=" [s]")
    par = doc.section("parameters")
    K = par.whole("terms", 0)
    vecs = {k: par.array(k, (n,), note) for k in BOUNDARY}
    a, b = (par.array(k, (n, K), f" ({n} joints x {K} terms)") for k in ("a", "b"))
    return Trajectory(t0, tf, *(vecs[k] for k in BOUNDARY), a, b)


def _times(doc: Document, t0: float, tf: float) -> np.ndarray:
    """Sample times: at least 2, increasing, within [t0, tf] [s]."""
    t = doc.array("t", (None,), " [s]")
    tol = 1e-9 * max(1.0, abs(t0), abs(tf))
    if t.size < 2 or np.any(np.diff(t) <= 0) or t[0] < t0 - tol or t[-1] > tf + tol:
        got = f"{t.size} time(s)" if t.size < 2 else f"times from {t[0]:g} to {t[-1]:g} s"
        raise doc.error("t", f"at least 2 increasing times within [t0, tf] = [{t0:g}, {tf:g}] s", got)
    return t


def _extra(doc: Document, n: int, joints: tuple[str, ...]) -> dict:
    """The free-form 'extra' object, with the parts the drawing tools read checked."""
    extra = doc.section("extra", default={})
    for k, item in enumerate(extra.items("obstacles", default=[])):
        read_obstacle(extra.entry("obstacles", k, item))
    extra.text("frame", default=None, null=True)
    if extra.raw("simulated", "", default=None) is not None:
        sim = extra.section("simulated")
        t = sim.array("t", (None,), " [s]")
        if t.size < 2 or np.any(np.diff(t) <= 0):
            raise sim.error("t", "at least 2 increasing times [s]", f"{t.size} time(s)")
        for key in ("q", "qd"):
            if key == "q" or sim.raw(key, "", default=None) is not None:
                sim.array(key, (t.size, n), _per_joint(joints))
    return dict(extra.data)


def _search_rows(doc: Document) -> dict:
    """cost_by_terms and starts (:mod:`planner.model.search`), empty when absent; null costs are nan."""
    nan = float("nan")
    steps, starts = [], []
    for k, item in enumerate(doc.items("cost_by_terms", default=[])):
        row = doc.entry("cost_by_terms", k, item)
        steps.append(
            TermsStep(row.whole("terms", 0), row.number("cost", null=nan), row.text("status"),
                      row.number("solve_time_s", at_least=0.0, unit=" [s]"))
        )  # fmt: skip
    for k, item in enumerate(doc.items("starts", default=[])):
        row = doc.entry("starts", k, item)
        starts.append(
            StartOutcome(row.whole("index", 0), row.number("cost", null=nan), row.text("status"),
                         row.whole("terms", -1, detail=" >= -1 (-1: no plan)"),
                         row.number("solve_time_s", at_least=0.0, unit=" [s]"),
                         row.text("message", default="", empty=True))
        )  # fmt: skip
    return {"cost_by_terms": tuple(steps), "starts": tuple(starts)}


def result_fields(doc: Document) -> dict:
    """Keyword arguments of :class:`planner.Result` from a trajectory document (status as stored)."""
    trajectory = read_trajectory(doc)
    joints = doc.names("joints", "joint names")
    n, inf = len(joints), np.inf
    t = _times(doc, trajectory.t0, trajectory.tf)
    rows = {k: doc.array(k, (t.size, n), f" ({t.size} samples x {n} joints)") for k in SAMPLED}
    return {
        "robot": doc.text("robot"),
        "joints": joints,
        "trajectory": trajectory,
        "cost": doc.number("cost", null=inf),
        "initial_cost": doc.number("initial_cost", null=inf),
        "success": doc.flag("success"),
        "status": doc.text("status"),
        "message": doc.text("message", default="", empty=True),
        "method": doc.text("method", default="", empty=True),
        "nit": doc.whole("iterations", 0, default=0),
        "nfev": doc.whole("evaluations", 0, default=0),
        "solve_time_s": doc.number("solve_time_s", at_least=0.0, unit=" [s]", default=0.0),
        "x": doc.array("x", (None,), default=[]),
        "t": t,
        **rows,
        "cost_terms": doc.numbers("cost_terms", null=inf, default={}),
        "cost_terms_unweighted": doc.numbers("cost_terms_unweighted", null=inf, default={}),
        "cost_weights": doc.numbers("cost_weights", default={}),
        "margins": doc.numbers("margins", null=inf, default={}),
        "extra": _extra(doc, n, joints),
        **_search_rows(doc),
    }
