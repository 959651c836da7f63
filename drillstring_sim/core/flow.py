"""The closed-form flow of one mode of the hybrid model, and the search for its first event.

ξ' = M·ξ + β with M, β constant has ξ(τ) = ξeq + V·(e^{λτ} ∘ c) (eigen-decomposition of M).
The switching functions g = G·ξ + g0 are sums of the same exponentials, scanned on a grid of
the internal step h and refined with Brent's method on the exact solution.

Speed without changing the results beyond rounding:

* on the grid τ = s + h·j, e^{λτ} = e^{λs}·e^{λh·j}: one table of e^{λh·j} per mode and step,
  so a block of 2048 grid points costs one small complex matrix product and no exponentials;
* the roots are refined on scalar (``cmath``) forms of the same functions, by ``brentq``: the
  algorithm of scipy.optimize.brentq step for step (its C code in Python), which spares the
  simulator the import of scipy.optimize (most of a short run's start-up);
* once a bound proves that no switching function can reach 0 again (all modes decay and the
  remaining swing is smaller than the distance of the equilibrium from 0), the scan stops;
* within a block, stretches of COARSE grid intervals where a bound on g (its values at the stretch's
  ends and a bound on |g'|) proves g < 0 are not evaluated point by point: only the others are, with
  the same table and the same flags, so the same grid intervals are refined and the same roots found;
* the states at the sample times are made in one numpy pass per mode (``sampling``), each conjugate
  pair of eigenvalues once.
"""

from __future__ import annotations

import cmath
import math

import numpy as np

BLOCK = 2048  # grid points per scanned block
COARSE = 16  # grid intervals per stretch that a bound may clear at once (divides BLOCK)
_EPS = 2.220446049250313e-16
_RTOL = 4 * _EPS  # scipy's default rtol


class Flow:
    """Closed-form solution of ξ' = M·ξ + β (β constant) on the active states."""

    def __init__(self, M: np.ndarray, G: np.ndarray, wt_row: int) -> None:
        self.M = M
        lam, V = np.linalg.eig(M)
        self.lam = lam
        self.V = V
        self.Vinv = np.linalg.inv(V)
        self.Minv = np.linalg.inv(M)
        if np.linalg.cond(V) > 1e10 or np.any(np.abs(lam) < 1e-12):
            raise ValueError("mode matrix is not safely diagonalisable")
        self.G = G  # switching functions g = G·ξ + g0, rows
        self.GV = G @ V
        self.gv2 = np.ascontiguousarray(
            np.concatenate([self.GV, self.GV * lam]), dtype=complex
        )  # eig is real when λ are
        self.wt_row = wt_row
        self.decays = not bool(np.any(lam.real > 0.0))
        self._wt_over_lam = V[wt_row] / lam
        self._lams = lam.astype(complex).tolist()
        self._grids: dict[float, np.ndarray] = {}
        self._cache: dict = {}  # ``sampling``, ``offsets`` and ``coarse_tables``, made when first asked for
        self.early = False  # set when the first event is expected in the first grid interval: looked at first

    def sampling(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What ``states`` and ``top_angle_increment`` are made of, with each conjugate pair of λ taken once
        (twice the real part): λ over the indices ``keep`` and B such that, with e = e^{λτ} ∘ c over those as
        float pairs, e @ B = (ξ − ξeq, ∫₀^τ (Ωt − Ωt,eq) ds + Re(c·V[Ωt]/λ))."""
        if "sampling" not in self._cache:
            lam, V = self.lam, self.V
            keep = np.flatnonzero(lam.imag >= 0.0)
            if np.sum(lam.imag > 0.0) != np.sum(lam.imag < 0.0):
                raise ValueError("complex eigenvalues not in conjugate pairs")
            weight = np.where(lam.imag[keep] > 0.0, 2.0, 1.0)[:, None]
            basis = np.concatenate([V.T[keep], (V[self.wt_row, keep] / lam[keep])[:, None]], axis=1) * weight
            basis = np.stack([basis.real, -basis.imag], axis=1).reshape(2 * keep.size, -1)  # Re(z·b), z as pairs
            self._cache["sampling"] = (lam[keep].astype(complex), basis, keep)
        return self._cache["sampling"]

    def anchor(self, xi0: np.ndarray, beta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        xeq = -self.Minv @ beta
        return xeq, self.Vinv @ (xi0 - xeq)

    def states(self, taus: np.ndarray, xeq: np.ndarray, c: np.ndarray) -> np.ndarray:
        """ξ at the times τ (N,) after the anchor: (N, n)."""
        ex = np.exp(np.multiply.outer(taus, self.lam))
        return xeq + ((ex * c) @ self.V.T).real

    def top_angle_increment(self, taus: np.ndarray, xeq: np.ndarray, c: np.ndarray) -> np.ndarray:
        """∫₀^τ Ωt ds at the times τ (N,)."""
        ex = np.expm1(np.multiply.outer(taus, self.lam)) / self.lam
        return xeq[self.wt_row] * taus + ((ex * c) @ self.V[self.wt_row]).real

    def end_state(self, tau: float, xeq: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, float]:
        """ξ at τ and ∫₀^τ Ωt ds: ``states`` and ``top_angle_increment`` at one time."""
        lt = self.lam * tau
        state = xeq + ((np.exp(lt) * c) @ self.V.T).real
        return state, float(xeq[self.wt_row] * tau + ((np.expm1(lt) * c) @ self._wt_over_lam).real)

    def switching(self, taus: np.ndarray, geq: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Switching functions and their time derivatives at τ: two (m, N) arrays."""
        ex = np.exp(np.multiply.outer(self.lam, taus))
        gc = self.GV * c
        return geq[:, None] + (gc @ ex).real, ((gc * self.lam) @ ex).real

    def grid_switching(
        self, start: float, h: float, n: int, geq: np.ndarray, c: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """``switching`` at τ = start + h·j, j = 0..n (n <= BLOCK): two (m, n + 1) arrays."""
        w = self.gv2 * (c * np.exp(self.lam * start))  # rows: the switching functions, then their derivatives
        both = w.view(np.float64) @ self.grid_table(h)[:, : n + 1]
        m = self.G.shape[0]
        return geq[:, None] + both[:m], both[m:]

    def grid_table(self, h: float) -> np.ndarray:
        """Rows Re, −Im of each e^{λh·j}, j = 0..BLOCK: Re(w·e^{λh·j}) = (w as float pairs)·table, a real product."""
        table = self._grids.get(h)
        if table is None:
            ex = np.exp(np.multiply.outer(self.lam, h * np.arange(BLOCK + 1)))
            table = self._grids[h] = np.stack([ex.real, -ex.imag], axis=1).reshape(2 * self.lam.size, BLOCK + 1)
        return table

    def offsets(self, geq: np.ndarray) -> tuple[np.ndarray, list[float]]:
        """2·g0 + 2e-9·|g0|, the last column of ``coarse_tables``' input, and g0 as floats (kept for the
        last g0 seen)."""
        last = self._cache.get("offsets")
        if last is None or last[0] is not geq:
            last = self._cache["offsets"] = (geq, (2.0 * geq + 2e-9 * np.abs(geq), geq.tolist()))
        return last[1]

    def coarse_tables(self, h: float) -> np.ndarray:
        """What ``block_event`` bounds a block with, as one matrix K: for the row of a switching function
        x = (w as float pairs, |w|, off) with w = GV·c·e^{λ·start} and off = 2·g0 + 2e-9·|g0|, (x·K)[q] =
        g(a) + g(b) + (b − a)·Σ |w·λ|·max e^{Re λ·(τ − start)} + 2e-9·(|g0| + Σ |w|) over the q-th stretch
        [a, b] of COARSE grid intervals (the exponential is largest at an end), and the last column Σ |w|."""
        K = self._cache.get(("coarse", h))
        if K is None:
            n = self.lam.size
            idx = np.arange(0, BLOCK + 1, COARSE)
            grow = np.exp(np.multiply.outer(self.lam.real, h * idx))
            table = self.grid_table(h)[:, idx]
            K = np.zeros((3 * n + 1, idx.size))
            K[: 2 * n, :-1] = table[:, :-1] + table[:, 1:]
            K[2 * n : 3 * n, :-1] = (COARSE * h) * np.abs(self.lam)[:, None] * np.maximum(
                grow[:, :-1], grow[:, 1:]
            ) + 2e-9
            K[2 * n : 3 * n, -1] = 1.0
            K[3 * n, :-1] = 1.0
            self._cache["coarse", h] = K
        return K

    def scalar_switching(self, row: int, geq: np.ndarray, c: np.ndarray):
        """Switching function ``row`` and its derivative as scalar functions of τ."""
        g0 = float(geq[row])
        terms = list(zip((self.GV[row] * c).tolist(), self._lams))
        dterms = [(a * lam, lam) for a, lam in terms]
        exp = cmath.exp

        def g(tau: float) -> float:
            return g0 + sum([(a * exp(lam * tau)).real for a, lam in terms])

        def dg(tau: float) -> float:
            return sum([(a * exp(lam * tau)).real for a, lam in dterms])

        return g, dg

    def never_switches_after(self, tau: float, geq: np.ndarray, c: np.ndarray) -> bool:
        """True if every switching function stays < 0 at all times >= τ (a bound, not samples).

        With no Re λ > 0, |Σ a·e^{λs}| <= Σ |a|·e^{Re λ·τ} for s >= τ, so g(s) < 0 for all
        s >= τ once geq + that bound < 0 (with a margin far above rounding)."""
        if not self.decays:
            return False
        bound = geq + (np.abs(self.GV * c) * np.exp(self.lam.real * tau)).sum(axis=1)
        return bool(np.all(bound < -1e-9 * (np.abs(geq) + 1.0)))


def first_event(flow: Flow, geq: np.ndarray, c: np.ndarray, span: float, h: float) -> float | None:
    """The first τ in (0, span] at which a switching function reaches 0 (crossing or graze)."""
    start = 0.0
    off = None
    while start < span:
        left = max(1, math.ceil((span - start) / h - 1e-9))
        n = min(BLOCK, left)
        if n == left or start + h * n >= span:  # the last block ends at span
            if start > 0.0 and flow.never_switches_after(start, geq, c):
                return None  # proven: no switching function reaches 0 in the rest of the span
            taus = start + h * np.arange(n + 1)
            taus = np.append(taus[taus < span], span)
            g, dg = flow.grid_switching(start, h, taus.size - 2, geq, c)
            ge, dge = flow.switching(taus[-1:], geq, c)
            return _scan(flow, geq, c, taus, np.concatenate([g, ge], axis=1), np.concatenate([dg, dge], axis=1))
        if off is None:
            off = flow.offsets(geq)
        best = block_event(flow, geq, c, start, h, off)
        if best is not None:
            return None if best < 0.0 else best
        start = float(start + h * n)
    return None


def block_event(
    flow: Flow, geq: np.ndarray, c: np.ndarray, start: float, h: float, off: tuple[np.ndarray, list[float]]
) -> float | None:
    """The first root in the full block of grid points τ = start + h·j, j = 0..BLOCK, as ``_scan`` of the
    whole block finds it, or −1.0 when (start > 0) no switching function can reach 0 after ``start``.

    Only stretches of COARSE grid intervals that a bound cannot clear are evaluated point by point and
    scanned: on a stretch [a, b] with |g'| <= D, g <= (g(a) + g(b))/2 + D·(b − a)/2, and
    |g'| <= Σ |a·λ|·e^{Re λ·τ} (largest at an end of the stretch), so a stretch where that is < 0 (with
    a margin far above rounding) holds no crossing and no graze that reaches 0 (``coarse_tables``).
    ``off`` is ``flow.offsets(geq)``."""
    m = geq.size
    off_col, g0 = off
    w = flow.gv2 * (c if start == 0.0 else c * np.exp(flow.lam * start))
    wf = w.view(np.float64)
    table = flow.grid_table(h)
    if start == 0.0 and flow.early:  # the first grid interval alone, before any bound
        best = scan_window(flow, geq, c, (start, h, 0), g0, (wf @ table[:, :2]).tolist())
        if best is not None:
            return best
    r = np.concatenate([wf[:m], np.abs(w[:m]), off_col[:, None]], axis=1) @ flow.coarse_tables(h)
    if start > 0.0 and flow.decays and bool(np.all(geq + r[:, -1] < -1e-9 * (np.abs(geq) + 1.0))):
        return -1.0  # the bound of ``never_switches_after``, at the block's start
    reach = r[0, :-1] >= 0.0 if m == 1 else (r[:, :-1] >= 0.0).any(axis=0)  # the stretches not cleared
    for q in reach.nonzero()[0].tolist():
        lo = q * COARSE
        best = scan_window(flow, geq, c, (start, h, lo), g0, (wf @ table[:, lo : lo + COARSE + 1]).tolist())
        if best is not None:
            return best
    return None


def scan_window(
    flow: Flow, geq: np.ndarray, c: np.ndarray, grid: tuple[float, float, int], g0: list[float], rows: list
) -> float | None:
    """``_scan`` of the grid points τ = start + h·(lo + j) of a block, given (start, h, lo), g0 as floats and
    the rows of ``grid_switching``'s product there as lists (the switching functions less g0, then their
    derivatives): the same values, the same intervals flagged, in the same order."""
    start, h, lo = grid
    m = len(g0)
    best = None
    for row in range(m):
        base, gr, dr = g0[row], rows[row], rows[m + row]
        fun = None
        right = base + gr[0]
        for j in range(len(gr) - 1):
            left, right = right, base + gr[j + 1]
            if not left < 0.0:
                continue
            crossing = not right < 0.0
            if not (crossing or (dr[j] > 0.0 and dr[j + 1] < 0.0)):
                continue
            ta = start + h * (lo + j)
            if best is not None and ta >= best:
                break
            fun = fun or flow.scalar_switching(row, geq, c)
            root = _refine(fun[0], fun[1], ta, start + h * (lo + j + 1), crossing)
            if root is not None:
                best = root if best is None else min(best, root)
                break
    return best


def _scan(
    flow: Flow, geq: np.ndarray, c: np.ndarray, tt: np.ndarray | tuple[float, float], gg: np.ndarray, dd: np.ndarray
) -> float | None:
    """Earliest root in the grid intervals of one block: crossings and grazes of each switching function."""
    neg = gg < 0.0
    cross = neg[:, :-1] & ~neg[:, 1:]  # g < 0 then >= 0
    # or a graze: g < 0 at both ends, g' from > 0 to < 0
    flagged = neg[:, :-1] & (~neg[:, 1:] | ((dd[:, :-1] > 0.0) & (dd[:, 1:] < 0.0)))
    if not flagged.any():
        return None
    if isinstance(tt, tuple):
        tt = tt[0] + tt[1] * np.arange(gg.shape[1])  # the grid start + h·j, as the caller would make it
    best = None
    for row in np.flatnonzero(flagged.any(axis=1)):
        g, dg = flow.scalar_switching(int(row), geq, c)
        for j in np.flatnonzero(flagged[row]):
            if best is not None and tt[j] >= best:
                break
            root = _refine(g, dg, float(tt[j]), float(tt[j + 1]), bool(cross[row, j]))
            if root is not None:
                best = root if best is None else min(best, root)
                break
    return best


def _refine(g, dg, ta: float, tb: float, crossing: bool) -> float | None:
    """The root of g in [ta, tb] (a crossing), or the first 0 before a graze's peak if g reaches 0.

    The grid values and these scalar functions agree to rounding; where they disagree on a sign,
    g (or dg) is within rounding of 0 at that end, which is then taken as the root (or the peak)."""
    if not crossing:
        if dg(ta) <= 0.0:
            peak = ta
        elif dg(tb) >= 0.0:
            peak = tb
        else:
            peak = brentq(dg, ta, tb, 1e-13, _RTOL)
        if g(peak) < 0.0:
            return None
        tb = peak
    gb = g(tb)
    if gb <= 0.0:
        return tb
    ga = g(ta)
    if ga >= 0.0:
        return ta
    return brentq(g, ta, tb, 1e-13, 4 * _EPS, ends=(ga, gb))


def brentq(
    f, xa: float, xb: float, xtol: float, rtol: float, maxiter: int = 100, ends: tuple[float, float] | None = None
) -> float:
    """A root of f in [xa, xb] (f(xa), f(xb) of opposite signs) by Brent's method: the iterates of
    scipy.optimize.brentq (scipy/optimize/Zeros/brentq.c), so the same function gives the same root.
    ``ends``: f(xa), f(xb) when the caller has them already."""
    xpre, xcur = xa, xb
    xblk = fblk = spre = scur = 0.0
    fpre, fcur = (f(xpre), f(xcur)) if ends is None else ends
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise ValueError("f(a) and f(b) must have different signs")
    for _ in range(maxiter):
        if fpre != 0.0 and fcur != 0.0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # interpolate
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # extrapolate
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre, scur = scur, stry  # good short step
            else:
                spre = scur = sbis  # bisect
        else:
            spre = scur = sbis  # bisect
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = f(xcur)
    raise RuntimeError(f"Brent's method did not converge in {maxiter} iterations")
