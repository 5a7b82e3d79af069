"""Weighted least squares of the model against the measurements, the parameters' covariance, their
95 % intervals and whether the data determine them (docs/commands.md "Fitting to pilot data").

The optimiser is scipy's `least_squares` (trust-region reflective, bounds) on the internal
variables of `coupling.fit.free` (ln of a ratio-scaled key, a range-scaled linear one), with a
forward-difference Jacobian of steps 0.01 in them (1 % of a log-scaled key): the model runs with common random numbers
(`coupling.fit.model`), so its output is smooth at that scale.

Weights. A column with `_sd` is weighted by those standard deviations. A column without is
weighted by its own residual scatter: a first fit with a provisional scale (a hundredth of the
column's range), then a second from there with each column's residual rms as its sd; its chi2
then carries no test of fit, and `sd_source` says so.

Intervals. The covariance is the Gauss-Newton one, (J^T W J)^-1, with two corrections that make
it honest for real data: residuals that are serially correlated (a model that misses a trend, a
smooth instrument) carry fewer independent pieces of information than rows, so each column's
weight is divided by its AR(1) variance inflation (1 + rho) / (1 - rho) (rho: the lag-1
autocorrelation of its residuals, 0 for white noise); and when chi2/dof exceeds 1 with given sds,
the covariance is scaled by it. The 95 % interval is the Wald one in the internal variable
(asymmetric in the key's own units for a log-scaled key); its ends are then checked on the
model itself: chi2 is evaluated at each end, the other parameters moved to their conditional
optimum of the linearised problem (a first-order profile), and an end whose rise of chi2 is not
within 30 % of the 95 % quantile (3.84 times the scale) is moved by secant steps along that
line until it is (the profile-likelihood end; `interval_method` says which). A profile that
does not reach the quantile within the bounds leaves that end at the bound.

Identifiability. A parameter is reported not identifiable, with no interval, when the data do
not respond to it (its Jacobian column vanishes), or when its interval covers at least 90 % of
its bounds (for a log-scaled key open to 0 or infinity: spans more than two decades) — the
columns then fix at most a combination of it with others, named by their correlation.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from coupling.fit.model import ModelCurves

DIFF_STEP = 1e-2
# the optimiser stops once a step moves the internal variables by < 1e-4 (0.01 % of a log key,
# far inside any interval) or chi2 by < 1e-6 relative: tighter only spends model runs
XTOL, FTOL = 1e-4, 1e-6
Q95 = 3.841458820694124  # chi2 quantile, 1 degree of freedom
Z95 = 1.959963984540054
PROFILE_TOLERANCE = 0.3  # an end is kept when its chi2 rise is within 30 % of the quantile
PROFILE_STEPS = 4  # secant steps per end at most
COVERS_BOUNDS = 0.9  # an interval over this share of the bounds: not identifiable
MAX_LOG_SPAN = math.log(100.0)  # nor one spanning more than two decades
AR1_CAP = 0.96  # the inflation (1 + rho) / (1 - rho) stays below 49
SENSITIVITY_FLOOR = 1e-9
UNRESOLVED = 1e-6  # a singular value below this fraction of the largest: a direction unresolved
MAX_U_STEP = 10.0  # a 95 % half-width beyond this (e^10 for a log key): unbounded, no profile
ALIKE = 0.99  # Jacobian columns this parallel: the data see the two keys only in combination


@dataclass
class FitResult:
    free: list
    x: np.ndarray  # [SI] fitted values
    u: np.ndarray
    cov_u: np.ndarray
    cov_x: np.ndarray
    stderr_x: np.ndarray
    ci_x: list  # (lo, hi) in SI, or None when not identifiable
    identifiable: list
    reasons: list  # why not identifiable (None when it is)
    interval_method: list
    correlation: np.ndarray
    residual_rms: dict
    chi2: float
    dof: int
    sd_source: dict
    inflation: dict  # column -> AR(1) variance inflation
    evaluations: int
    wall_time_s: float
    message: str
    model_at_data: dict  # column -> model at the data's times (best fit)
    band_at_data: dict  # column -> 1.96 sd of the model from the parameter covariance
    table: object = None  # the model's time series at the best fit

    @property
    def chi2_per_dof(self) -> float | None:
        return self.chi2 / self.dof if self.dof > 0 else None


class _Objective:
    """Weighted residuals in the internal variables, with the evaluations kept by u."""

    def __init__(self, curves: ModelCurves):
        self.curves = curves
        self.data = curves.data
        self.free = curves.free
        self.masks = {c: np.isfinite(v) for c, v in self.data.values.items()}
        self.sigma = {}
        self._memo: dict = {}

    def x_of(self, u) -> list[float]:
        return [fk.from_internal(float(ui)) for fk, ui in zip(self.free, u)]

    def model(self, u) -> dict:
        key = tuple(float(v) for v in u)
        if key not in self._memo:
            self._memo[key] = self.curves.curves(self.x_of(u))
        return self._memo[key]

    def raw(self, u) -> dict:
        m = self.model(u)
        return {c: (m[c] - self.data.values[c])[self.masks[c]] for c in self.data.columns}

    def __call__(self, u) -> np.ndarray:
        r = self.raw(u)
        return np.concatenate([r[c] / self.sigma[c] for c in self.data.columns])

    def chi2(self, u) -> float:
        return float(np.sum(self(u) ** 2))

    def jacobian(self, u, lb, ub) -> np.ndarray:
        """Forward differences of DIFF_STEP in each internal variable (backward at an upper
        bound); scipy's relative steps vanish at u = 0, where every fit starts."""
        u = np.asarray(u, dtype=float)
        f0 = self(u)
        J = np.empty((f0.size, u.size))
        for i in range(u.size):
            h = DIFF_STEP if u[i] + DIFF_STEP <= ub[i] else -DIFF_STEP
            v = u.copy()
            v[i] += h
            J[:, i] = (self(v) - f0) / h
        return J


def _provisional_sigma(data, column: str) -> np.ndarray:
    v = data.values[column][np.isfinite(data.values[column])]
    scale = float(np.ptp(v)) / 100.0 if v.size > 1 else 0.0
    return np.full(v.size, scale if scale > 0 else max(abs(float(v[0])) / 100.0, 1e-12))


def _ar1(r: np.ndarray) -> float:
    if r.size < 3 or not np.any(r):
        return 0.0
    d = r - r.mean()
    den = float(d @ d)
    return 0.0 if den == 0 else float(d[1:] @ d[:-1]) / den


def fit(curves: ModelCurves, log=lambda _m: None) -> FitResult:
    from scipy.optimize import least_squares

    t0 = time.perf_counter()
    obj = _Objective(curves)
    data, free = obj.data, obj.free
    p = len(free)
    lb = np.array([fk.internal_bounds()[0] for fk in free])
    ub = np.array([fk.internal_bounds()[1] for fk in free])
    given = {c: data.sd[c] is not None for c in data.columns}
    for c in data.columns:
        obj.sigma[c] = (data.sd[c][obj.masks[c]] if given[c] else _provisional_sigma(data, c))
    u = np.zeros(p)
    passes = 1 if all(given.values()) else 2
    res = None
    for k in range(passes):
        res = least_squares(obj, u, jac=lambda v: obj.jacobian(v, lb, ub), bounds=(lb, ub),
                            method="trf", x_scale=1.0, xtol=XTOL, ftol=FTOL, gtol=FTOL, max_nfev=60 * p)
        u = res.x
        log(f"  pass {k + 1}: chi2 {2 * res.cost:.4g}, {curves.evaluations} model runs, "
            + ", ".join(f"{fk.key} = {fk.in_unit(x):.4g} {fk.unit}".rstrip()
                        for fk, x in zip(free, obj.x_of(u))))
        if k + 1 < passes:  # weights from the scatter of the columns without sd
            raw = obj.raw(u)
            for c in data.columns:
                if not given[c]:
                    rms = float(np.sqrt(np.mean(raw[c] ** 2)))
                    obj.sigma[c] = np.full(raw[c].size, rms if rms > 0 else obj.sigma[c][0])
    J = np.asarray(res.jac, dtype=float)
    raw = obj.raw(u)
    n_rows = {c: int(obj.masks[c].sum()) for c in data.columns}
    inflation, weights = {}, []
    for c in data.columns:
        rho = min(max(_ar1(raw[c] / obj.sigma[c]), 0.0), AR1_CAP)
        inflation[c] = (1.0 + rho) / (1.0 - rho)
        weights.append(np.full(n_rows[c], 1.0 / math.sqrt(inflation[c])))
    Jw = J * np.concatenate(weights)[:, None]
    chi2 = obj.chi2(u)
    dof = sum(n_rows.values()) - p
    scale = max(1.0, chi2 / dof) if dof > 0 and all(given.values()) else 1.0
    cov_u, sens = _covariance(Jw, scale)
    se_u = np.sqrt(np.clip(np.diag(cov_u), 0.0, np.inf))
    x = np.array(obj.x_of(u))
    ci_u, method = [], []
    for i in range(p):
        if not np.isfinite(se_u[i]) or sens[i] < SENSITIVITY_FLOOR or Z95 * se_u[i] > MAX_U_STEP:
            ci_u.append((-math.inf, math.inf))
            method.append("none")
            continue
        lo_hi, how = _profile_ends(obj, u, cov_u, i, lb, ub, scale, weights)
        ci_u.append(lo_hi)
        method.append(how)
    identifiable, reasons, ci_x = [], [], []
    corr = _correlation(cov_u)
    alike = _alike(Jw)
    for i, fk in enumerate(free):
        why = _not_identifiable(fk, i, sens, ci_u[i], lb, ub, alike)
        identifiable.append(why is None)
        reasons.append(why)
        ci_x.append(None if why else (fk.from_internal(max(ci_u[i][0], lb[i])),
                                      fk.from_internal(min(ci_u[i][1], ub[i]))))
    D = np.array([fk.dx_du(ui) for fk, ui in zip(free, u)])
    cov_x = cov_u * np.outer(D, D)
    best = obj.model(u)
    band = _bands(J, obj, cov_u)
    sd_source = {c: "data" if given[c] else "residuals" for c in data.columns}
    table = curves.tables.get(tuple(float(v) for v in x))
    return FitResult(
        free=free, x=x, u=u, cov_u=cov_u, cov_x=cov_x, stderr_x=np.sqrt(np.clip(np.diag(cov_x), 0, np.inf)),
        ci_x=ci_x, identifiable=identifiable, reasons=reasons, interval_method=method,
        correlation=corr,
        residual_rms={c: float(np.sqrt(np.mean(raw[c] ** 2))) for c in data.columns},
        chi2=chi2, dof=dof, sd_source=sd_source, inflation=inflation,
        evaluations=curves.evaluations, wall_time_s=time.perf_counter() - t0,
        message=str(res.message), model_at_data=best, band_at_data=band, table=table)


def _covariance(Jw: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """(J^T J)^-1 scale by SVD (an unresolved direction: infinite variance), and each column's
    sensitivity (its norm relative to the largest)."""
    norms = np.linalg.norm(Jw, axis=0)
    sens = norms / norms.max() if norms.max() > 0 else np.zeros_like(norms)
    if norms.max() == 0:
        return np.full((Jw.shape[1],) * 2, np.inf), sens
    _, s, vt = np.linalg.svd(Jw, full_matrices=False)
    tiny = s < s.max() * UNRESOLVED
    cov = np.zeros((vt.shape[1],) * 2)
    for k in range(s.size):
        outer = np.outer(vt[k], vt[k])
        if tiny[k]:  # an unresolved direction: infinite variance wherever it reaches
            cov = cov + np.where(np.abs(outer) > 1e-12, np.inf, 0.0)
        else:
            cov = cov + outer / s[k] ** 2
    return cov * scale, sens


def _correlation(cov: np.ndarray) -> np.ndarray:
    d = np.sqrt(np.diag(cov))
    with np.errstate(invalid="ignore", divide="ignore"):
        c = cov / np.outer(d, d)
    c[~np.isfinite(c)] = np.nan
    np.fill_diagonal(c, 1.0)
    return c


def _profile_ends(obj, u, cov_u, i, lb, ub, scale, weights):
    """The 95 % ends of parameter i in u (module docstring): Wald, checked and if need be moved
    along the conditional line of the linearised problem."""
    target = Q95 * scale
    se = math.sqrt(cov_u[i, i])
    direction = cov_u[:, i] / cov_u[i, i]  # d u_others / d u_i at the conditional optimum
    w = np.concatenate(weights)
    how = "wald"
    ends = []
    r0 = obj(u) * w
    base = float(r0 @ r0)

    def rise(step):
        r = obj(np.clip(u + step * direction, lb, ub)) * w
        return float(r @ r) - base

    for sign in (-1.0, 1.0):
        room = (u[i] - lb[i]) if sign < 0 else (ub[i] - u[i])
        step = min(Z95 * se, room)
        if step <= 0:
            ends.append(u[i])
            continue
        d = rise(sign * step)
        if step < Z95 * se and d < target:
            ends.append(u[i] + sign * step)  # the bound comes first
            continue
        if abs(d / target - 1.0) <= PROFILE_TOLERANCE:
            ends.append(u[i] + sign * step)
            continue
        how = "profile"
        # secant on sqrt(rise) (nearly linear in the step for a near-quadratic chi2)
        s0, f0 = 0.0, -math.sqrt(target)
        s1, f1 = step, math.sqrt(max(d, 0.0)) - math.sqrt(target)
        for _ in range(PROFILE_STEPS):
            if f1 == f0:
                break
            s2 = s1 - f1 * (s1 - s0) / (f1 - f0)
            s2 = min(max(s2, 0.1 * step), room, 10.0 * step)
            d2 = rise(sign * s2)
            s0, f0, s1, f1 = s1, f1, s2, math.sqrt(max(d2, 0.0)) - math.sqrt(target)
            if abs(d2 / target - 1.0) <= 0.05 or (s2 >= room and d2 < target):
                break
        ends.append(u[i] + sign * s1)
    return (ends[0], ends[1]), how


def _alike(Jw: np.ndarray) -> np.ndarray:
    """Cosines between the weighted Jacobian's columns: +-1 when the data respond to two keys
    in the same way (only a combination of them is determined)."""
    n = np.linalg.norm(Jw, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = (Jw.T @ Jw) / np.outer(n, n)
    c[~np.isfinite(c)] = 0.0
    return c


def _not_identifiable(fk, i, sens, ci, lb, ub, alike) -> str | None:
    partner = ""
    others = [(abs(alike[i, j]), j) for j in range(alike.shape[0]) if j != i]
    if others:
        r, j = max(others)
        if r > ALIKE:
            partner = (f"; the data respond to it as to free key {j + 1} (Jacobian columns "
                       f"parallel, cos = {alike[i, j]:+.4f}): they fix a combination of the two")
    if sens[i] < SENSITIVITY_FLOOR:
        return "the measured columns do not respond to it" + partner
    lo, hi = ci
    if not (math.isfinite(lo) and math.isfinite(hi)) and not (math.isfinite(lb[i]) and math.isfinite(ub[i])):
        return "its interval is unbounded" + partner
    lo_c, hi_c = max(lo, lb[i]), min(hi, ub[i])
    if math.isfinite(lb[i]) and math.isfinite(ub[i]):
        if (hi_c - lo_c) >= COVERS_BOUNDS * (ub[i] - lb[i]):
            return "its 95 % interval covers its bounds" + partner
    if fk.scale == "log" and (hi_c - lo_c) > MAX_LOG_SPAN:
        return "its 95 % interval spans more than two decades" + partner
    return None


def _bands(J: np.ndarray, obj: _Objective, cov_u: np.ndarray) -> dict:
    """1.96 sd of the model at the data's times from the parameter covariance (delta method)."""
    out, row = {}, 0
    finite = np.isfinite(cov_u).all()
    for c in obj.data.columns:
        n = int(obj.masks[c].sum())
        Jc = J[row:row + n] * obj.sigma[c][:, None]  # unweighted: model units per u
        row += n
        full = np.full(obj.data.time_s.size, np.nan)
        if finite:
            var = np.einsum("ij,jk,ik->i", Jc, cov_u, Jc)
            full[obj.masks[c]] = Z95 * np.sqrt(np.clip(var, 0, np.inf))
        out[c] = full
    return out
