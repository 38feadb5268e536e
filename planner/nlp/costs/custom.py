"""User-defined cost terms: Python callables g(t, q, qd, qdd, tau) and f(q(tf), qd(tf), tf).

The callables see physical quantities, not the decision vector, so their partial
derivatives are chained with the sample Jacobians exactly like the built-in terms;
when the user gives no gradient, the partials are central finite differences in the
callable's own arguments (2 (1 + 4n) calls of a g vectorised over the samples, or
2 (2n + 1) calls of f), never differences of the whole NLP.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.exceptions import InvalidInputError
from planner.model.objective import IntegralCost, TerminalCost
from planner.nlp.costs.builtin import CostTerm, integral
from planner.nlp.program import NLP, Samples

STEP = 1e-6  # relative central-difference step


def _step(v: np.ndarray) -> np.ndarray:
    return STEP * np.maximum(1.0, np.abs(v))


def _call_g(spec: IntegralCost, args: tuple, N: int) -> np.ndarray:
    try:
        out = np.asarray(spec.g(*args), dtype=float)
    except InvalidInputError:
        raise
    except Exception as exc:  # the user's code: report it as bad input, not a traceback
        raise InvalidInputError(f"cost '{spec.name}': g(t, q, qd, qdd, tau) raised {exc!r}") from None
    if out.shape != (N,):
        out = np.broadcast_to(out, (N,)) if out.size in (1, N) else out
    if out.shape != (N,) or not np.all(np.isfinite(out)):
        raise InvalidInputError(
            f"cost '{spec.name}': g(t, q, qd, qdd, tau) must return {N} finite values (one per sample), "
            f"got shape {np.shape(out)}"
        )
    return np.array(out, dtype=float)


def integrand_partials(spec: IntegralCost, args: tuple) -> list[np.ndarray]:
    """[dg/dt (N,), dg/dq, dg/dqd, dg/dqdd, dg/dtau (N, n)] at the samples ``args``."""
    t = args[0]
    N = t.size
    if spec.gradient is not None:
        try:
            parts = [np.asarray(p, dtype=float) for p in spec.gradient(*args)]
        except Exception as exc:
            raise InvalidInputError(f"cost '{spec.name}': gradient raised {exc!r}") from None
        shapes = [a.shape for a in args]
        if len(parts) != 5 or any(p.shape != s for p, s in zip(parts, shapes)):
            raise InvalidInputError(
                f"cost '{spec.name}': gradient must return (dg/dt, dg/dq, dg/dqd, dg/dqdd, dg/dtau) "
                f"shaped {shapes}, got {[p.shape for p in parts]}"
            )
        return parts
    parts = []
    for k, a in enumerate(args):
        cols = [None] if a.ndim == 1 else range(a.shape[1])
        d = np.zeros_like(a)
        for c in cols:
            idx = (slice(None),) if c is None else (slice(None), c)
            h = _step(a[idx])
            up, down = a.copy(), a.copy()
            up[idx] += h
            down[idx] -= h
            plus = list(args)
            plus[k] = up
            minus = list(args)
            minus[k] = down
            d[idx] = (_call_g(spec, tuple(plus), N) - _call_g(spec, tuple(minus), N)) / (2 * h)
        parts.append(d)
    return parts


class _UserSpec:
    """Name, weight and unit of a user cost term, read from its ``spec``."""

    spec: IntegralCost | TerminalCost

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def weight(self) -> float:
        return self.spec.weight

    @property
    def unit(self) -> str:
        return self.spec.unit


@dataclass(frozen=True)
class UserIntegral(_UserSpec, CostTerm):
    """weight * int g dt for an :class:`IntegralCost`."""

    spec: IntegralCost

    def _evaluate(self, nlp: NLP, smp: Samples, gradient: bool):
        args = (smp.t, smp.q, smp.qd, smp.qdd, smp.tau)
        f = _call_g(self.spec, args, smp.t.size)
        if not gradient:
            return nlp.integrate(f, smp.duration), None
        gt, gq, gqd, gqdd, gtau = integrand_partials(self.spec, args)
        df = (
            np.einsum("jr,jrx->jx", gq, smp.dq)
            + np.einsum("jr,jrx->jx", gqd, smp.dqd)
            + np.einsum("jr,jrx->jx", gqdd, smp.dqdd)
            + np.einsum("jr,jrx->jx", gtau, smp.dtau)
        )
        if nlp.free_time:  # t = t0 + (tf - t0) s
            df[:, -1] += gt * smp.s
        return integral(nlp, smp, f, df)


def _call_f(spec: TerminalCost, q: np.ndarray, qd: np.ndarray, tf: float) -> float:
    try:
        out = np.asarray(spec.f(q, qd, tf), dtype=float)
    except InvalidInputError:
        raise
    except Exception as exc:
        raise InvalidInputError(f"cost '{spec.name}': f(q_tf, qd_tf, tf) raised {exc!r}") from None
    if out.size != 1 or not np.isfinite(out).all():
        raise InvalidInputError(f"cost '{spec.name}': f(q_tf, qd_tf, tf) must return one finite number")
    return float(out.reshape(()))


@dataclass(frozen=True)
class UserTerminal(_UserSpec, CostTerm):
    """weight * f(q(tf), qd(tf), tf) for a :class:`TerminalCost`."""

    spec: TerminalCost

    def _evaluate(self, nlp: NLP, smp: Samples, gradient: bool):
        q, qd, tf = smp.q[-1].copy(), smp.qd[-1].copy(), float(smp.t[-1])
        value = _call_f(self.spec, q, qd, tf)
        if not gradient:
            return value, None
        if self.spec.gradient is not None:
            try:
                gq, gqd, gtf = self.spec.gradient(q, qd, tf)
                gq, gqd, gtf = (
                    np.asarray(gq, float).reshape(q.shape),
                    np.asarray(gqd, float).reshape(q.shape),
                    float(gtf),
                )
            except Exception as exc:
                raise InvalidInputError(
                    f"cost '{self.name}': gradient must return (df/dq (n,), df/dqd (n,), df/dtf), "
                    f"failed: {exc!r}"
                ) from None
        else:
            gq, gqd = np.zeros_like(q), np.zeros_like(qd)
            for vec, out in ((q, gq), (qd, gqd)):
                for i in range(vec.size):
                    h = _step(vec[i])
                    saved = vec[i]
                    vec[i] = saved + h
                    up = _call_f(self.spec, q, qd, tf)
                    vec[i] = saved - h
                    down = _call_f(self.spec, q, qd, tf)
                    vec[i] = saved
                    out[i] = (up - down) / (2 * h)
            h = float(_step(np.array(tf)))
            gtf = (_call_f(self.spec, q, qd, tf + h) - _call_f(self.spec, q, qd, tf - h)) / (2 * h)
        grad = gq @ smp.dq[-1] + gqd @ smp.dqd[-1]
        if nlp.free_time:
            grad[-1] += gtf
        return value, grad
