"""robokit's own solvers of the frictional contact problem of §5.5.1, on arrays.

Given the Delassus matrix G = G_c ``(m, m)`` (symmetric positive semi-definite: redundant contacts make it
singular) and the free term g ``(m,)`` — a_{c,f} at the acceleration level, J_c v_f at the velocity level
(§5.4.2, the SPEC's conventions) — find λ and σ = G λ + g such that, per unilateral point contact i
(λ_i = [λ_t1, λ_t2, λ_n], normal last),

    λ_i ∈ K_μ,     σ̃_i = σ_i + μ‖σ_{i,T}‖ e_n ∈ K_μ*,     λ_iᵀ σ̃_i = 0,                        (NCP)

Signorini's 0 ≤ λ_n ⊥ σ_n ≥ 0 and Coulomb's law (sticking: σ_T = 0; sliding: λ_T = −μ λ_n σ_T/‖σ_T‖ and
σ_n = 0) in one cone complementarity problem, through De Saxcé's correction μ‖σ_T‖ e_n [De Saxcé, Feng 1998;
Acary, Brémond, Huber 2018]. Bilateral blocks (frame contacts; point contacts without μ when ``bilateral``
is asked) have λ_i free and σ_i = 0.

Two solvers, each returning an :class:`NCPResult`:

- :func:`pgs`: projected Gauss–Seidel, block by block [Jean 1999]; for a unilateral block
  λ_i ← P_{K_μ}(λ_i − ω σ̃_i / L_i), L_i = λ_max(G_ii), with the exact cone projection of
  :mod:`robokit.contact.cones`; for a bilateral block the exact block solve λ_i ← λ_i − ω G_ii⁺ σ_i.
- :func:`admm`: ADMM on the splitting λ = z, z ∈ K, with De Saxcé's correction refreshed every iteration and
  the penalty ρ adapted from the spectrum of G [Carpentier et al. 2024].

Both stop when the NCP residual (:func:`ncp_residual`: the worst of the cone violation, the dual
feasibility of σ̃ and the complementarity |λᵀσ̃|) is at most ``tolerance``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from robokit import _validate
from robokit._conventions import Contact
from robokit.contact.cones import _project_rows, project3
from robokit.errors import InvalidArgument

__all__ = [
    "NCPBlocks",
    "NCPResidual",
    "NCPResult",
    "admm",
    "blocks",
    "ncp_residual",
    "pgs",
]

#: Default iteration budgets (PGS converges in tens to a few hundred sweeps on the course's scenes).
PGS_MAX_ITERATIONS = 2000
ADMM_MAX_ITERATIONS = 2000


class NCPBlocks(NamedTuple):
    """The block structure of λ: for each contact its first row, its size and μ (None: bilateral)."""

    starts: tuple[int, ...]
    sizes: tuple[int, ...]
    mus: tuple[float | None, ...]

    @property
    def size(self) -> int:
        """m, the number of rows."""
        return sum(self.sizes)

    @property
    def unilateral(self) -> np.ndarray:
        """Indices of the unilateral blocks."""
        return np.array([i for i, m in enumerate(self.mus) if m is not None], dtype=int)


def blocks(contacts: Sequence[Contact], mu: float | None = None, *, bilateral: bool = False) -> NCPBlocks:
    """The :class:`NCPBlocks` of ``contacts``: frame contacts are bilateral; a point contact uses its own μ,
    else ``mu``, else — only if ``bilateral`` — is solved bilaterally.

    Raises:
        InvalidArgument: an empty list, something that is not a Contact, or a point contact with no μ (named)
            and neither ``mu`` nor ``bilateral``.
    """
    if isinstance(contacts, Contact) or not isinstance(contacts, Sequence) or len(contacts) == 0:
        raise InvalidArgument(
            f"contacts: expected a non-empty sequence of Contact, received {type(contacts).__name__} "
            f"{contacts!r}"[:200]
        )
    default = None if mu is None else _validate.scalar(mu, "mu", nonnegative=True)
    flag = _validate.flag(bilateral, "bilateral")
    starts, sizes, mus = [], [], []
    row = 0
    for i, c in enumerate(contacts):
        if not isinstance(c, Contact):
            raise InvalidArgument(f"contacts[{i}]: expected a Contact, received {type(c).__name__}")
        m: float | None
        if c.kind == "frame":
            m = None
        elif c.mu is not None:
            m = float(c.mu)
        elif default is not None:
            m = default
        elif flag:
            m = None
        else:
            label = c.name or repr(c.frame)
            raise InvalidArgument(
                f"contacts[{i}] ({label}): a unilateral point contact needs Coulomb's μ; give the Contact a mu "
                "or pass mu= to the solver"
            )
        starts.append(row)
        sizes.append(c.size)
        mus.append(m)
        row += c.size
    return NCPBlocks(tuple(starts), tuple(sizes), tuple(mus))


class NCPResidual(NamedTuple):
    """The parts of the NCP residual (each ≥ 0) and their maximum ``total``.

    Attributes:
        cone: max_i ‖λ_i − P_{K_μ}(λ_i)‖ over unilateral blocks [force].
        dual: max_i dist(σ̃_i, K_μ*) over unilateral blocks, and ‖σ_i‖∞ over bilateral ones [velocity or
            acceleration].
        complementarity: max_i |λ_iᵀσ̃_i| over unilateral blocks [force × velocity or acceleration].
        total: the maximum of the three.
    """

    cone: float
    dual: float
    complementarity: float
    total: float


@dataclass(frozen=True)
class NCPResult:
    """One solve of the NCP on arrays.

    Attributes:
        forces: λ ``(m,)`` (inside the cones exactly for ADMM; within the residual for PGS).
        sigma: σ = G λ + g ``(m,)``.
        iterations: sweeps (PGS) or ADMM iterations done.
        converged: the residual reached ``tolerance``.
        reason: ``"converged"``, ``"max_iterations"`` or ``"diverged"`` (a non-finite iterate: the last finite
            one is returned).
        residual: the :class:`NCPResidual` of (forces, sigma).
        method: ``"pgs"`` or ``"admm"``.
        rho: ADMM's final penalty (0 for PGS).
    """

    forces: np.ndarray
    sigma: np.ndarray
    iterations: int
    converged: bool
    reason: str
    residual: NCPResidual
    method: str
    rho: float = 0.0


def _check_problem(G: Any, g: Any, structure: NCPBlocks, warm_start: Any) -> tuple[np.ndarray, ...]:
    m = structure.size
    Gm = _validate.matrix(G, (m, m), "G")
    gv = _validate.vector(g, m, "g")
    if not np.allclose(Gm, Gm.T, rtol=1e-9, atol=1e-12 * max(1.0, float(np.abs(Gm).max()))):
        raise InvalidArgument("G: the Delassus matrix must be symmetric")
    lam0 = np.zeros(m) if warm_start is None else _validate.vector(warm_start, m, "warm_start").copy()
    return Gm, gv, lam0


def _unilateral_rows(structure: NCPBlocks) -> tuple[np.ndarray, np.ndarray]:
    """(k, 3) row indices of the unilateral blocks and their μ ``(k,)``."""
    idx = [s for s, m in zip(structure.starts, structure.mus, strict=True) if m is not None]
    rows = np.array([[s, s + 1, s + 2] for s in idx], dtype=int).reshape(-1, 3)
    mus = np.array([m for m in structure.mus if m is not None], dtype=float)
    return rows, mus


def _bilateral_rows(structure: NCPBlocks) -> np.ndarray:
    out = [
        np.arange(s, s + n)
        for s, n, m in zip(structure.starts, structure.sizes, structure.mus, strict=True)
        if m is None
    ]
    return np.concatenate(out) if out else np.zeros(0, dtype=int)


def _desaxce(sigma_rows: np.ndarray, mus: np.ndarray) -> np.ndarray:
    """σ̃ = σ + μ‖σ_T‖ e_n, row by row ``(k, 3)``."""
    out = sigma_rows.copy()
    out[:, 2] += mus * np.hypot(sigma_rows[:, 0], sigma_rows[:, 1])
    return out


def _residual(
    lam: np.ndarray,
    sigma: np.ndarray,
    rows: np.ndarray,
    mus: np.ndarray,
    bil: np.ndarray,
    desaxce: bool = True,
) -> NCPResidual:
    cone = dual = comp = 0.0
    if rows.shape[0]:
        L = lam[rows]
        S = _desaxce(sigma[rows], mus) if desaxce else sigma[rows]
        d = L - _project_rows(L, mus)
        cone = float(np.sqrt((d * d).sum(axis=1)).max())
        e = _project_rows(-S, mus)  # S − P_{K*}(S) = −P_K(−S)
        dual = float(np.sqrt((e * e).sum(axis=1)).max())
        comp = float(np.abs((L * S).sum(axis=1)).max())
    if bil.size:
        dual = max(dual, float(np.abs(sigma[bil]).max()))
    return NCPResidual(cone, dual, comp, max(cone, dual, comp))


def ncp_residual(
    forces: Any,
    sigma: Any,
    contacts: Sequence[Contact],
    *,
    mu: float | None = None,
    bilateral: bool = False,
) -> NCPResidual:
    """The NCP residual of (λ, σ) for ``contacts`` (block structure and μ as :func:`blocks`).

    Raises:
        DimensionError: λ or σ not of length m. NonFiniteInput: NaN or inf. InvalidArgument: as :func:`blocks`.
    """
    structure = blocks(contacts, mu, bilateral=bilateral)
    lam = _validate.vector(forces, structure.size, "forces")
    sig = _validate.vector(sigma, structure.size, "sigma")
    rows, mus = _unilateral_rows(structure)
    return _residual(lam, sig, rows, mus, _bilateral_rows(structure))


def _limits(tolerance: Any, max_iterations: Any) -> tuple[float, int]:
    return (
        _validate.scalar(tolerance, "tolerance", positive=True),
        _validate.integer(max_iterations, "max_iterations", minimum=1),
    )


def pgs(
    G: Any,
    g: Any,
    contacts: Sequence[Contact],
    *,
    mu: float | None = None,
    bilateral: bool = False,
    tolerance: float = 1e-10,
    max_iterations: int = PGS_MAX_ITERATIONS,
    warm_start: Any = None,
    relaxation: float = 1.0,
    step: str = "cone",
) -> NCPResult:
    """Block projected Gauss–Seidel on the NCP of §5.5.1 [Jean 1999; Acary, Brémond, Huber 2018].

    One sweep visits the contacts in order; with σ_i = g_i + Σ_j G_ij λ_j computed from the latest λ:

    - ``step="cone"`` (default), a unilateral block takes the projected step
      λ_i ← P_{K_μ}(λ_i − (ω / L_i) σ̃_i), σ̃_i = σ_i + μ‖σ_{i,T}‖ e_n, L_i = λ_max(G_ii), whose fixed points
      are exactly the solutions of the NCP (−σ̃_i lies in the normal cone of K_μ at λ_i).
    - ``step="split"``, the classical normal-then-tangent update: λ_n ← max(0, λ_n − ω σ_n / G_nn), then
      λ_T ← the projection of λ_T − (ω / L_T) σ_T on the disk of radius μ λ_n, L_T = λ_max(G_TT) (σ
      refreshed between the two); its fixed points are Signorini's and Coulomb's conditions directly.

    Why not the full block inverse λ_i ← P_K(λ_i − G_ii⁻¹ σ̃_i): with a non-isotropic G_ii its fixed point
    is −G_ii⁻¹σ̃_i ∈ N_K(λ_i), which is not the NCP (the projection would have to be taken in the G_ii
    metric); the scalar step 1/λ_max(G_ii) is the largest one whose fixed point is exact. A bilateral block
    does use the block inverse (the pseudo-inverse for a singular block): λ_i ← λ_i − ω G_ii⁺ σ_i.

    Args:
        G: the Delassus matrix ``(m, m)``, symmetric positive semi-definite.
        g: the free term ``(m,)``.
        contacts: the contacts (block sizes, μ, bilateral rows; :func:`blocks`).
        mu: μ for point contacts that have none. bilateral: solve such contacts bilaterally instead.
        tolerance: stop when :func:`ncp_residual` ≤ tolerance (checked after each sweep).
        max_iterations: sweeps at most.
        warm_start: an initial λ ``(m,)`` (projected onto the cones first), e.g. the previous time step's.
        relaxation: ω ∈ (0, 2): over- (ω > 1) or under-relaxation of each step.
        step: ``"cone"`` or ``"split"``.

    Returns:
        :class:`NCPResult` (method ``"pgs"``); never raises for a non-converged solve.

    Raises:
        DimensionError, NonFiniteInput: bad arrays. InvalidArgument: G not symmetric, ω ∉ (0, 2), an unknown
        step, a contact without μ, empty contacts.
    """
    structure = blocks(contacts, mu, bilateral=bilateral)
    Gm, gv, lam = _check_problem(G, g, structure, warm_start)
    tol, iters = _limits(tolerance, max_iterations)
    omega = _validate.scalar(relaxation, "relaxation", positive=True)
    if not omega < 2.0:
        raise InvalidArgument(f"relaxation: expected ω in (0, 2), received {omega}")
    kind = _validate.choice(step, ("cone", "split"), "step")
    return _pgs(Gm, gv, structure, lam, tol, iters, omega, kind)


def _pgs(
    G: np.ndarray,
    g: np.ndarray,
    structure: NCPBlocks,
    lam: np.ndarray,
    tol: float,
    iters: int,
    omega: float,
    kind: str,
) -> NCPResult:
    rows, mus = _unilateral_rows(structure)
    bil = _bilateral_rows(structure)
    plan: list[tuple[Any, ...]] = []  # per block: what its update needs, computed once
    for s, n, m in zip(structure.starts, structure.sizes, structure.mus, strict=True):
        Gi = G[s : s + n, s : s + n]
        if m is None:
            plan.append((s, n, None, G[s : s + n], omega * np.linalg.pinv(Gi, rcond=1e-12, hermitian=True)))
            continue
        top = float(np.linalg.eigvalsh(Gi)[-1])
        if kind == "cone":
            plan.append((s, n, m, G[s : s + n], omega / top if top > 0.0 else 0.0))
        else:
            top_t = float(np.linalg.eigvalsh(Gi[:2, :2])[-1])
            step_n = omega / Gi[2, 2] if Gi[2, 2] > 0.0 else 0.0
            plan.append((s, n, m, G[s : s + n], (step_n, omega / top_t if top_t > 0.0 else 0.0)))
    for s, _n, m, _, _ in plan:  # the warm start inside the cones
        if m is not None:
            lam[s : s + 3] = project3(lam[s], lam[s + 1], lam[s + 2], m)
    sigma = G @ lam + g
    residual = _residual(lam, sigma, rows, mus, bil)
    if residual.total <= tol:
        return NCPResult(lam, sigma, 0, True, "converged", residual, "pgs")
    last = lam.copy()
    for sweep in range(1, iters + 1):
        for s, n, m, Grow, h in plan:
            if m is None:
                lam[s : s + n] -= h @ (Grow @ lam + g[s : s + n])
                continue
            si = Grow @ lam + g[s : s + 3]
            t1, t2, nn = float(lam[s]), float(lam[s + 1]), float(lam[s + 2])
            s1, s2, sn = float(si[0]), float(si[1]), float(si[2])
            if kind == "cone":
                sn += m * math.hypot(s1, s2)
                lam[s : s + 3] = project3(t1 - h * s1, t2 - h * s2, nn - h * sn, m)
            else:
                step_n, step_t = h
                nn = max(0.0, nn - step_n * sn)
                lam[s + 2] = nn
                si = Grow[:2] @ lam + g[s : s + 2]
                a, b = t1 - step_t * float(si[0]), t2 - step_t * float(si[1])
                r, radius = math.hypot(a, b), m * nn
                if r > radius:
                    a, b = (a * radius / r, b * radius / r) if r > 0.0 else (0.0, 0.0)
                lam[s], lam[s + 1] = a, b
        if not np.isfinite(lam).all():
            sigma = G @ last + g
            return NCPResult(
                last, sigma, sweep, False, "diverged", _residual(last, sigma, rows, mus, bil), "pgs"
            )
        sigma = G @ lam + g
        residual = _residual(lam, sigma, rows, mus, bil)
        if residual.total <= tol:
            return NCPResult(lam, sigma, sweep, True, "converged", residual, "pgs")
        last[:] = lam
    return NCPResult(lam, sigma, iters, False, "max_iterations", residual, "pgs")


def admm(
    G: Any,
    g: Any,
    contacts: Sequence[Contact],
    *,
    mu: float | None = None,
    bilateral: bool = False,
    tolerance: float = 1e-10,
    max_iterations: int = ADMM_MAX_ITERATIONS,
    warm_start: Any = None,
    rho: float | None = None,
    adaptive: bool = True,
) -> NCPResult:
    """ADMM on the NCP of §5.5.1 with De Saxcé's correction [Carpentier et al. 2024].

    The NCP is the optimality system of min ½λᵀGλ + (g + s)ᵀλ over λ ∈ K (K = ∏ K_μ, ℝⁿ on bilateral
    blocks) at the fixed point s = μ‖σ_T‖ e_n of De Saxcé's correction. Splitting λ = z, z ∈ K, with the
    scaled multiplier u, each iteration is

        λ ← (G + ρI)⁻¹ (ρ(z − u) − g − s)        (one eigendecomposition of G, so ρ changes for free)
        z ← P_K(λ + u),     u ← u + λ − z,     s ← μ‖σ_T(z)‖ e_n with σ = G z + g,

    whose fixed point satisfies G z + g + s = −ρu ∈ K* ∩ z^⊥ (z ∈ K): the NCP. G only positive
    semi-definite (redundant contacts) is fine, since ρ > 0. The penalty starts at ρ₀ = √(ℓ L) (ℓ, L: the
    smallest non-zero and the largest eigenvalue of G) and, when ``adaptive``, is multiplied (divided) by
    κ^0.1 (κ = L/ℓ, at least 2) when the primal residual ‖λ − z‖ exceeds (falls below) 10 × the dual one
    ρ‖z − z_prev‖ — the spectral rule of [Carpentier et al. 2024] with the residual balancing of
    [Boyd et al. 2011].

    Args:
        G, g, contacts, mu, bilateral, tolerance, max_iterations, warm_start: as :func:`pgs`.
        rho: the initial penalty (> 0); None: √(ℓ L).
        adaptive: adapt ρ.

    Returns:
        :class:`NCPResult` (method ``"admm"``, ``forces`` = z exactly inside the cones, ``rho`` the final ρ).

    Raises:
        as :func:`pgs`.
    """
    structure = blocks(contacts, mu, bilateral=bilateral)
    Gm, gv, lam = _check_problem(G, g, structure, warm_start)
    tol, iters = _limits(tolerance, max_iterations)
    rho0 = None if rho is None else _validate.scalar(rho, "rho", positive=True)
    return _admm(Gm, gv, structure, lam, tol, iters, rho0, _validate.flag(adaptive, "adaptive"))


def _project_k(x: np.ndarray, rows: np.ndarray, mus: np.ndarray) -> np.ndarray:
    out = x.copy()
    if rows.shape[0]:
        out[rows] = _project_rows(x[rows], mus)
    return out


def _admm(
    G: np.ndarray,
    g: np.ndarray,
    structure: NCPBlocks,
    lam0: np.ndarray,
    tol: float,
    iters: int,
    rho0: float | None,
    adaptive: bool,
    desaxce: bool = True,
) -> NCPResult:
    """ADMM's loop (inputs checked); ``desaxce=False`` solves the convex cone QP min ½λᵀGλ + gᵀλ, λ ∈ K
    (§5.5.2's relaxed problem with the exact cone) instead of the NCP."""
    rows, mus = _unilateral_rows(structure)
    bil = _bilateral_rows(structure)
    w, V = np.linalg.eigh(0.5 * (G + G.T))
    w = np.maximum(w, 0.0)
    top = float(w[-1]) if w.size else 0.0
    if top <= 0.0:
        top = 1.0
    positive = w[w > 1e-12 * top]
    low = float(positive[0]) if positive.size else top
    kappa = max(top / low, 2.0)
    factor = kappa**0.1
    rho = rho0 if rho0 is not None else math.sqrt(low * top)
    z = _project_k(lam0, rows, mus)
    u = np.zeros_like(z)
    sigma = G @ z + g
    s = np.zeros_like(z)
    if desaxce and rows.shape[0]:
        s[rows[:, 2]] = mus * np.hypot(sigma[rows[:, 0]], sigma[rows[:, 1]])
    residual = _residual(z, sigma, rows, mus, bil, desaxce)
    if residual.total <= tol:
        return NCPResult(z, sigma, 0, True, "converged", residual, "admm", rho)
    last = z.copy()
    for it in range(1, iters + 1):
        rhs = rho * (z - u) - g - s
        lam = V @ ((V.T @ rhs) / (w + rho))
        z_prev = z
        z = _project_k(lam + u, rows, mus)
        u = u + lam - z
        sigma = G @ z + g
        if desaxce and rows.shape[0]:
            s = np.zeros_like(z)
            s[rows[:, 2]] = mus * np.hypot(sigma[rows[:, 0]], sigma[rows[:, 1]])
        if not (np.isfinite(z).all() and np.isfinite(u).all()):
            sigma = G @ last + g
            return NCPResult(
                last,
                sigma,
                it,
                False,
                "diverged",
                _residual(last, sigma, rows, mus, bil, desaxce),
                "admm",
                rho,
            )
        residual = _residual(z, sigma, rows, mus, bil, desaxce)
        if residual.total <= tol:
            return NCPResult(z, sigma, it, True, "converged", residual, "admm", rho)
        last = z
        if adaptive:
            primal = float(np.abs(lam - z).max())
            dual = rho * float(np.abs(z - z_prev).max())
            if primal > 10.0 * dual:
                rho *= factor
                u /= factor
            elif dual > 10.0 * primal:
                rho /= factor
                u *= factor
    return NCPResult(z, sigma, iters, False, "max_iterations", residual, "admm", rho)
