"""A batched IMEX stepper for per-mode block systems (the schemes, as data: core/schemes.py).

The problems solved here have, for every horizontal mode ``m``, the form

    M_m dx/dt = L_m x + N(x, t)        at the "equation" rows,
    C_m x     = g                      at the "constraint" (boundary) rows,

with dense ``(n, n)`` matrices ``M_m, L_m, C_m`` (collocation with boundary rows
replaced; ``M`` is zero and ``L`` is ``C`` at the constraint rows).  ``N`` is evaluated
explicitly; the boundary values ``g`` are imposed at the new time level (held fixed
over a step, i.e. a zero-order hold of the actuator).  Every implicit operator
``a M - dt b L`` (boundary rows replaced) is inverted once per (dt, scheme), stacked
over modes, and applied as one batched matrix product.

State arrays are ``(B, n_modes, n)`` complex: a leading batch axis of independent
plants.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import kernels
from .blocks import GroupedBlocks, apply_blocks, split_complex
from .threads import run_parts, split_range, threads_for
from .schemes import PUBLIC_SCHEMES, SCHEMES, MultistepScheme, RungeKuttaScheme, get_scheme  # noqa: F401

__all__ = [
    "MultistepScheme",
    "RungeKuttaScheme",
    "SCHEMES",
    "get_scheme",
    "BlockSystem",
    "BlockStepper",
    "apply_blocks",
    "split_complex",
    "GroupedBlocks",
]


# ----------------------------------------------------------------------------- systems
def _axpy(a: float, x: np.ndarray, y: np.ndarray) -> None:
    """``y += a x`` in place, without a temporary."""
    if _daxpy is not None and x.dtype == y.dtype and y.dtype.char in "dD" and y.dtype.isnative \
            and x.flags.c_contiguous and y.flags.c_contiguous:
        yf = y.reshape(-1).view(np.float64)
        z = _daxpy(x.reshape(-1).view(np.float64), yf, a=a)
        if z is not yf and not np.shares_memory(z, yf):  # pragma: no cover - copied by f2py
            yf[...] = z
        return
    y += a * x


try:
    from scipy.linalg.blas import daxpy as _daxpy
except Exception:  # pragma: no cover
    _daxpy = None


class SymmetricSolver:
    """Per-mode inverses that exploit two symmetries of the operators (exact, not approximate).

    * Shared operators: modes ``i`` with ``rep[i] = j`` have the same operator as mode ``j``
      (for example ``+kz`` and ``-kz`` when only ``kz^2`` enters), so one inverse serves both.
    * Reflection: with the rows scaled by ``sign`` (+-1), the operator commutes with the
      reversal of the node order (``y -> -y`` on a symmetric grid), so in the basis of even and
      odd node combinations its inverse is two blocks of about ``n/2``: a quarter of the
      flops and half the memory of the dense inverse.  With ``segments = s`` the unknown
      vector is ``s`` fields of ``n / s`` nodes each (``[w | theta]``) and the reflection
      reverses the node order within each field.

    Built by :meth:`BlockSystem.solver` when the system declares ``shared_modes`` and/or
    ``reflect_sign`` (and ``reflect_segments``); called as ``solver(x)`` on ``(B, m, n)``
    right-hand sides.
    """

    def __init__(self, inv_rep: np.ndarray, rep: np.ndarray, sign: np.ndarray | None, tol: float = 1e-6,
                 segments: int = 1, operator: np.ndarray | None = None):
        """``inv_rep``: the inverses of the representatives' operators (rows scaled by
        ``sign``), or None with ``operator`` the (row-scaled) operators themselves: with the
        reflection their even and odd blocks are then inverted, which is cheaper and more
        accurate than projecting a dense inverse (whose rounding is about cond * eps)."""
        if (inv_rep is None) == (operator is None):
            raise ValueError("give the inverses or the operators")
        if inv_rep is None and sign is None:
            inv_rep = BlockSystem._invert(operator)
        r, n, _ = (operator if inv_rep is None else inv_rep).shape
        self.n = n
        self.sign = None if sign is None else np.broadcast_to(np.asarray(sign, dtype=float), (len(rep), n))
        self.parity = sign is not None
        segments = int(segments)
        if segments < 1 or n % segments:
            raise ValueError(f"segments must divide the block size {n}, got {segments}")
        self.seg = segments
        ns = n // segments  # nodes per field
        h = ns // 2
        self.h = h
        self.odd = ns % 2 == 1
        if self.parity:
            c = 1.0 / np.sqrt(2.0)
            pe = np.zeros((ns, h + self.odd))
            po = np.zeros((ns, h))
            for j in range(h):
                pe[j, j] = pe[ns - 1 - j, j] = c
                po[j, j], po[ns - 1 - j, j] = c, -c
            if self.odd:
                pe[h, h] = 1.0
            # one copy per field: the even (odd) coordinates of field f are columns
            # f (h + odd) ... of Pe (f h ... of Po)
            Pe, Po = np.kron(np.eye(segments), pe), np.kron(np.eye(segments), po)
            G = operator if inv_rep is None else inv_rep
            Ge = Pe.T @ G @ Pe
            Go = Po.T @ G @ Po
            off = np.abs(Pe.T @ G @ Po).max() + np.abs(Po.T @ G @ Pe).max()
            # the off-parity blocks are zero in exact arithmetic; what is left is the rounding
            # of the operator (about eps) or of the inverse (about cond * eps), which a
            # structural error would far exceed
            if off > tol * np.abs(G).max():
                raise ValueError(f"operators do not commute with the reflection (off-parity part {off:.2e})")
            if inv_rep is None:
                Ge, Go = BlockSystem._invert(Ge), BlockSystem._invert(Go)
            # the blocks act on the plain sums and differences of mirrored nodes and give
            # the halves of the result: the 1/sqrt(2) of both projections is folded in
            se = np.full(h + self.odd, c)
            if self.odd:
                se[h] = 1.0
            se = np.tile(se, segments)
            Ge = se[:, None] * Ge * se[None, :]
            Go = 0.5 * Go
            self.blocks = [split_complex(Ge), split_complex(Go)]
            if kernels.available():
                cplx = np.iscomplexobj(Ge) or np.iscomplexobj(Go)
                kind = complex if cplx else float
                self._kernel = (np.ascontiguousarray(Ge, dtype=kind), np.ascontiguousarray(Go, dtype=kind),
                                np.ascontiguousarray(self.sign))
            # the rows the sign flips (for some mode), with the signs there
            flip = np.flatnonzero((self.sign < 0).any(axis=0))
            self.flip_rows = flip
            self.flip_sign = np.ascontiguousarray(self.sign[:, flip])
        else:
            self.blocks = [split_complex(inv_rep)]
        # modes grouped by how many share an inverse (1 or 2 with the +-kz symmetry)
        rep = np.asarray(rep)
        uniq, inv_idx = np.unique(rep, return_inverse=True)
        self._rep_index = np.ascontiguousarray(inv_idx.reshape(-1), dtype=np.int64)  # mode -> its block
        if uniq.size != r:
            raise ValueError("one inverse per representative mode expected")
        members = [np.flatnonzero(inv_idx == u) for u in range(r)]
        self.groups = []
        for size in sorted({len(mm) for mm in members}):
            sel = np.array([u for u in range(r) if len(members[u]) == size])
            cols = np.array([members[u] for u in sel])  # (r_size, size)
            # the transposed blocks of this group, real and imaginary parts side by side,
            # gathered once: the right-hand sides multiply them as rows (x^T G^T)
            blocks = []
            for Br, Bi in self.blocks:
                W = Br[sel].transpose(0, 2, 1)
                if Bi is not None:
                    W = np.concatenate([W, Bi[sel].transpose(0, 2, 1)], axis=-1)
                blocks.append((np.ascontiguousarray(W), Bi is not None))
            self.groups.append((blocks, cols))
        del self.blocks

    @staticmethod
    def _apply(block, Z):
        """``Z`` (r_s, 2, c, k) real: the real and imaginary parts of ``c`` right-hand sides per
        block as rows -> the real and imaginary parts of the results, each (r_s, c, k)."""
        W, cplx = block
        rs, _, c, k = Z.shape
        R = np.matmul(Z.reshape(rs, 2 * c, k), W)  # [Re x; Im x] [Re G^T | Im G^T]
        if not cplx:
            return R[:, :c], R[:, c:]
        return R[:, :c, :k] - R[:, c:, k:], R[:, :c, k:] + R[:, c:, :k]

    _kernel = None  # (Ge, Go, sign) for kernels.parity_blocks: the even/odd blocks (real or complex)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        B, m, n = x.shape
        nt = threads_for(x.size * n, threshold=2_000_000)
        if self._kernel is not None and kernels.enabled():  # any batch: faster than numpy's dense product
            Ge, Go, sign = self._kernel
            return kernels.parity_blocks(Ge, Go, self._rep_index, sign, self.seg, np.asarray(x, dtype=complex),
                                         threads=nt)
        out = np.empty((B, m, n), dtype=complex)
        run_parts(self._solve_share, [(x, out, t, nt) for t in range(nt)])
        return out

    def _solve_share(self, x: np.ndarray, out: np.ndarray, share: int, shares: int) -> None:
        """The modes of share ``share`` of ``shares`` (a contiguous range of the representatives
        of every group) of ``x`` into ``out``: each mode's products are the same whatever the
        split."""
        B, m, n = x.shape
        h, odd, sg = self.h, self.odd, self.seg
        ns = n // sg
        for blocks_all, cols_all in self.groups:
            ranges = split_range(cols_all.shape[0], shares)
            if share >= len(ranges):
                continue
            r0, r1 = ranges[share]
            cols = cols_all[r0:r1]
            blocks = [(W[r0:r1], cplx) for W, cplx in blocks_all]
            rs, size = cols.shape
            c = size * B
            flat = cols.reshape(-1)
            xs = x[:, flat]  # (B, rs * size, n)
            if self.parity and self.flip_rows.size:
                xs[:, :, self.flip_rows] *= self.flip_sign[flat]
            src = xs.reshape(B, rs, size, n).transpose(1, 2, 0, 3)  # (rs, size, B, n)
            ys = np.empty_like(xs)
            dst = ys.reshape(B, rs, size, n).transpose(1, 2, 0, 3)
            if not self.parity:
                Z = np.empty((rs, 2, size, B, n))
                Z[:, 0], Z[:, 1] = src.real, src.imag
                yr, yi = self._apply(blocks[0], Z.reshape(rs, 2, c, n))
                dst.real[...] = yr.reshape(rs, size, B, n)
                dst.imag[...] = yi.reshape(rs, size, B, n)
            else:
                # sums and differences of node j and its mirror ns - 1 - j, field by field
                fs = (sg,) if sg > 1 else ()
                if sg > 1:  # (rs, size, B, sg, ns) views
                    src, dst = (a.reshape(B, rs, size, sg, ns).transpose(1, 2, 0, 3, 4) for a in (xs, ys))
                lo, hi = src[..., :h], src[..., ::-1][..., :h]
                Ze = np.empty((rs, 2, size, B) + fs + (h + odd,))
                Zo = np.empty((rs, 2, size, B) + fs + (h,))
                for part, (a, b) in enumerate(((lo.real, hi.real), (lo.imag, hi.imag))):
                    np.add(a, b, out=Ze[:, part, ..., :h])
                    np.subtract(a, b, out=Zo[:, part])
                if odd:
                    Ze[:, 0, ..., h] = src[..., h].real
                    Ze[:, 1, ..., h] = src[..., h].imag
                ye = self._apply(blocks[0], Ze.reshape(rs, 2, c, sg * (h + odd)))
                yo = self._apply(blocks[1], Zo.reshape(rs, 2, c, sg * h))
                for part, d in enumerate((dst.real, dst.imag)):
                    e = ye[part].reshape((rs, size, B) + fs + (h + odd,))
                    o = yo[part].reshape((rs, size, B) + fs + (h,))
                    np.add(e[..., :h], o, out=d[..., :h])
                    np.subtract(e[..., :h], o, out=d[..., ::-1][..., :h])
                    if odd:
                        d[..., h] = e[..., h]
            out[:, flat] = ys


@dataclass
class BlockSystem:
    """Per-mode linear operators of one implicit system.

    Parameters
    ----------
    M, L : (m, n, n) arrays
        Mass and linear operators at the equation rows (rows flagged as constraints
        are ignored).
    C : (m, n, n) array
        Constraint operators; only the constraint rows are used.
    constraint : (m, n) bool array
        Which rows are boundary/constraint rows, per mode.
    """

    M: np.ndarray
    L: np.ndarray
    C: np.ndarray
    constraint: np.ndarray
    mass_fn: object = None
    """Optional structured ``x -> M x`` (same result as the dense product, faster)."""
    shared_modes: np.ndarray | None = None
    """Optional ``(m,)`` ints: mode ``i`` has exactly the operator of mode ``shared_modes[i]``
    (a representative with ``shared_modes[j] = j``); the solver then inverts each once."""
    reflect_sign: np.ndarray | None = None
    """Optional ``(n,)`` or ``(m, n)`` +-1: with the rows scaled by it, each mode's operator commutes with
    the reversal of the node order; the solver then works on even and odd parts
    (:class:`SymmetricSolver`).  Checked when the solver is built."""
    reflect_segments: int = 1
    """With ``reflect_sign``: the unknown vector is this many fields of equal length and the
    reflection reverses the node order within each (``[w | theta]``: 2)."""
    _cache: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        m, n, _ = self.M.shape
        for name in ("L", "C"):
            if getattr(self, name).shape != (m, n, n):
                raise ValueError(f"BlockSystem.{name} must have shape {(m, n, n)}")
        if self.constraint.shape != (m, n):
            raise ValueError(f"BlockSystem.constraint must have shape {(m, n)}")
        self.constraint = self.constraint.astype(bool)
        self.equation_mask = (~self.constraint).astype(float)
        self._con_idx = np.nonzero(self.constraint)

    def zero_constraint_rows(self, x: np.ndarray) -> np.ndarray:
        """``x *= equation_mask`` in place, for ``(B, m, n)`` arrays: only the few constraint
        entries are touched."""
        x[(slice(None),) + self._con_idx] = 0.0
        return x

    @property
    def shape(self):
        return self.M.shape[:2]

    def operator(self, a: float, b_dt: float, modes=None) -> np.ndarray:
        """``a M - b_dt L`` with the constraint rows replaced by ``C`` (all modes, or the
        indices ``modes``)."""
        if modes is None:
            M, L, C, con = self.M, self.L, self.C, self.constraint
        else:
            M, L, C, con = self.M[modes], self.L[modes], self.C[modes], self.constraint[modes]
        A = a * M - b_dt * L
        return np.where(con[..., None], C, A)

    def solver(self, a: float, b_dt: float):
        """The inverse of :meth:`operator` in the form :func:`apply_blocks` applies fastest."""
        key = ("split", float(a), float(b_dt))
        out = self._cache.get(key)
        if out is None:
            if self.shared_modes is None and self.reflect_sign is None:
                out = GroupedBlocks.of(split_complex(self.inverse(a, b_dt)))
            else:
                m = self.M.shape[0]
                rep = np.arange(m) if self.shared_modes is None else np.asarray(self.shared_modes)
                reps = np.unique(rep)
                A = self.operator(a, b_dt, modes=reps)
                if self.reflect_sign is not None:
                    sign = np.broadcast_to(np.asarray(self.reflect_sign, dtype=float), (m, A.shape[-1]))
                    A = A * sign[reps][..., None]
                out = SymmetricSolver(None, rep, self.reflect_sign, segments=self.reflect_segments, operator=A)
            self._cache[key] = out
        return out

    @staticmethod
    def _invert(A):
        cond = np.linalg.cond(A)
        if not np.all(np.isfinite(cond)) or np.max(cond) > 1e15:
            raise np.linalg.LinAlgError(f"implicit operator is singular or ill-conditioned (cond={np.max(cond):.2e})")
        return np.linalg.inv(A)

    def inverse(self, a: float, b_dt: float, modes=None) -> np.ndarray:
        """Stacked inverse of :meth:`operator`, cached per ``(a, b_dt)``; ``modes`` (indices)
        inverts only those (not cached)."""
        if modes is not None:
            return self._invert(self.operator(a, b_dt, modes=np.atleast_1d(modes)))
        key = (float(a), float(b_dt))
        inv = self._cache.get(key)
        if inv is None:
            inv = self._cache[key] = self._invert(self.operator(a, b_dt))
        return inv

    def mass(self, x: np.ndarray) -> np.ndarray:
        if self.mass_fn is not None:
            return self.mass_fn(x)
        return apply_blocks(self._split("M"), x)

    def linear(self, x: np.ndarray) -> np.ndarray:
        return apply_blocks(self._split("L"), x)

    def _split(self, name):
        key = ("op", name)
        out = self._cache.get(key)
        if out is None:
            out = self._cache[key] = GroupedBlocks.of(split_complex(getattr(self, name)))
        return out

    def reduced(self, mode: int):
        """Continuous-time operator of one mode on the constrained subspace.

        With ``Z`` an orthonormal basis of ``{x : C x = 0}`` (homogeneous constraints)
        and ``E`` the equation rows, ``x = Z y`` and ``dy/dt = A y`` with
        ``A = (E M Z)^{-1} E L Z``.  Returns ``(A, Z)``.
        """
        import scipy.linalg

        con = self.constraint[mode]
        Z = scipy.linalg.null_space(self.C[mode][con])
        E = ~con
        MZ = self.M[mode][E] @ Z
        LZ = self.L[mode][E] @ Z
        return np.linalg.solve(MZ, LZ), Z

    def eigenvalues(self, mode: int = 0) -> np.ndarray:
        """Eigenvalues of :meth:`reduced` for one mode (all finite), by decreasing real part."""
        A, _ = self.reduced(mode)
        ev = np.linalg.eigvals(A)
        return ev[np.argsort(-ev.real)]


class BlockStepper:
    """Advance a list of :class:`BlockSystem` s with one IMEX scheme and fixed ``dt``.

    Parameters
    ----------
    systems : list of BlockSystem
    explicit : callable
        ``explicit(states, t) -> list`` of explicit terms, one ``(B, m, n)`` array per
        system (values at the equation rows matter).
    dt : float
    scheme : str or scheme object
    explicit_mass : bool
        If true, ``explicit(states, t)`` returns ``(N, Mx)``: the explicit terms and the
        mass products ``M x`` of the same states (one array per system each).  A plant
        whose nonlinear term already computes what ``M x`` needs (e.g. ``D^2 v`` for
        ``lap v``) saves a product that way; the stepper then never calls ``mass`` on a
        state it has evaluated explicitly.
    """

    def __init__(self, systems, explicit, dt: float, scheme="sbdf2", explicit_mass: bool = False):
        if not dt > 0:
            raise ValueError(f"dt must be positive, got {dt}")
        self.systems = list(systems)
        self._explicit = explicit
        self.explicit_mass = bool(explicit_mass)
        self.dt = float(dt)
        self.scheme = get_scheme(scheme) if isinstance(scheme, str) else scheme
        self._plans = {}
        self.reset_history()
        # factor every operator now: the step is the hot path
        for sch in self._chain():
            for s in self.systems:
                if sch.kind == "multistep":
                    s.solver(sch.a[0], self.dt * sch.b[0])
                else:
                    for i in range(1, sch.stages):
                        s.solver(1.0, self.dt * sch.A[i][i])

    def explicit(self, states, t):
        """The explicit terms of ``states`` (a list, one array per system)."""
        return self.explicit_and_mass(states, t)[0]

    def explicit_and_mass(self, states, t):
        """``(N, Mx)``: the explicit terms and the mass products of ``states``."""
        if self.explicit_mass:
            N, Mx = self._explicit(states, t)
            return list(N), list(Mx)
        N = self._explicit(states, t)
        return N, [s.mass(x) for s, x in zip(self.systems, states)]

    def _chain(self):
        out = [self.scheme]
        while getattr(out[-1], "startup", None):
            out.append(get_scheme(out[-1].startup))
        return out

    def reset_history(self, members=None):
        """Forget the multistep history, for all plants or for the batch members
        ``members`` (an index or boolean mask): call after a state is set by hand.
        Those members restart with the scheme's start-up steps."""
        if members is None:
            self._hist = []  # newest first: per system dict of Mx, Lx, N (full batch)
            self._count = None
        elif self._count is not None:
            self._count[members] = 0
        self._full = False  # whether every member has the whole history (_groups)

    def history_state(self) -> dict:
        """The multistep history as plain arrays, for a checkpoint (see :meth:`set_history_state`).

        Keys ``h{j}_{i}_{Mx|Lx|N}`` (history level j, newest first; system i) and
        ``count``; entries not yet computed are absent.  Restoring it gives the next
        :meth:`step` bit for bit the result it would have had.
        """
        out = {}
        if self._count is not None:
            out["count"] = self._count.copy()
        for j, entry in enumerate(self._hist):
            for i, d in enumerate(entry):
                for key, val in d.items():
                    if val is not None:
                        out[f"h{j}_{i}_{key}"] = np.array(val, copy=True)
        return out

    def set_history_state(self, state: dict) -> None:
        """Restore a history written by :meth:`history_state` (an empty one resets it)."""
        if "count" not in state:
            self.reset_history()
            return
        depth = 1 + max((int(k.split("_")[0][1:]) for k in state if k.startswith("h")), default=-1)
        ns = len(self.systems)
        hist = []
        for j in range(depth):
            hist.append([{key: (np.array(state[f"h{j}_{i}_{key}"]) if f"h{j}_{i}_{key}" in state else None)
                          for key in ("Mx", "Lx", "N")} for i in range(ns)])
        self._hist = hist
        self._count = np.array(state["count"], dtype=int)
        self._full = False

    # ------------------------------------------------------------------ stepping
    def step(self, states, t: float, bc_values):
        """One step from time ``t``.

        ``states``: list of ``(B, m, n)`` arrays; ``bc_values``: list (one per system) of
        ``(B, m, n)`` arrays holding the boundary values at the constraint rows (zeros
        elsewhere), or ``None`` for homogeneous constraints.  Returns the new states.
        """
        if self.scheme.kind == "rk":
            return self._step_rk(states, t, bc_values)
        return self._step_ms(states, t, bc_values)

    def _impose(self, s, rhs, g, copy=True):
        if copy:
            rhs = np.array(rhs, copy=True)
        s.zero_constraint_rows(rhs)
        if g is not None:
            rhs = rhs + g
        return rhs

    def _terms(self, sch):
        """The history terms of a multistep right-hand side, ``(j, key)`` in the order the sums
        are formed, and their coefficients as an array (cached per scheme)."""
        out = self._plans.get(sch.name)
        if out is None:
            dt = self.dt
            plan = [(j, key, coef) for j in range(1, sch.steps + 1)
                    for key, coef in (("Mx", -sch.a[j]), ("Lx", dt * sch.b[j]), ("N", dt * sch.c[j])) if coef]
            out = self._plans[sch.name] = ([(j, key) for j, key, _ in plan], np.array([c for *_, c in plan]))
        return out

    def _groups(self, B):
        """The members grouped by the scheme their history allows: ``[(scheme, idx)]`` with
        ``idx`` None for all members."""
        depth = self.scheme.steps
        if self._full:  # every member has the whole history (the counts stay at depth)
            return [(self.scheme, None)]
        self._count = np.minimum(self._count + 1, depth)
        groups = []
        left = np.ones(B, dtype=bool)
        for sch in self._chain():
            sel = left & (self._count >= sch.steps)
            if sel.any():
                groups.append((sch, None if sel.all() else np.flatnonzero(sel)))
                left &= ~sel
        self._full = bool(self._count.min() >= depth)
        return groups

    def _step_ms(self, states, t, bc_values):
        B = states[0].shape[0]
        depth = self.scheme.steps
        if self._count is None or self._count.shape[0] != B:
            self._hist = []
            self._count = np.zeros(B, dtype=int)
            self._full = False
        N, Mx = self.explicit_and_mass(states, t)
        self._hist.insert(0, [{"Mx": mx, "Lx": None, "N": n} for mx, n in zip(Mx, N)])
        del self._hist[depth:]
        groups = self._groups(B)
        dt = self.dt
        new = list(states) if groups[0][1] is None else [np.empty_like(x) for x in states]
        for sch, idx in groups:
            terms, coefs = self._terms(sch)
            for i, s in enumerate(self.systems):
                arrs = []
                for j, key in terms:
                    h = self._hist[j - 1][i]
                    if key == "Lx" and h["Lx"] is None:
                        if j != 1:
                            raise RuntimeError(f"scheme {sch.name} needs L x^(n+1-{j}), which was not kept")
                        h["Lx"] = s.linear(states[i])
                    arrs.append(h[key] if idx is None else h[key][idx])
                g = bc_values[i] if bc_values is not None else None
                if g is not None and idx is not None:
                    g = g[idx]
                rhs = kernels.combine(coefs, arrs, s._con_idx, g) if kernels.enabled() else None
                if rhs is None:  # numpy: the same sums
                    rhs = float(coefs[0]) * arrs[0]
                    for coef, term in zip(coefs[1:], arrs[1:]):
                        _axpy(float(coef), term, rhs)
                    s.zero_constraint_rows(rhs)
                    if g is not None:
                        rhs += g
                out = apply_blocks(s.solver(sch.a[0], dt * sch.b[0]), rhs)
                if idx is None:
                    new[i] = out
                else:
                    new[i][idx] = out
        return new

    def _step_rk(self, states, t, bc_values):
        sch = self.scheme
        dt = self.dt
        later0 = range(1, sch.stages)
        if self.explicit_mass and any(sch.Ahat[r][0] for r in later0):
            N0, Mx0 = self.explicit_and_mass(states, t)  # one evaluation gives both
        else:
            N0, Mx0 = None, [s.mass(x) for s, x in zip(self.systems, states)]
        Y = list(states)
        LY, NY = [], []
        for i in range(sch.stages):
            if i > 0:
                new = []
                for k, s in enumerate(self.systems):
                    rhs = None  # Mx0 + sum of the stage terms, formed in place (same sums)
                    for j in range(i):
                        for c, Z in ((sch.A[i][j], LY), (sch.Ahat[i][j], NY)):
                            if c:
                                term = (dt * c) * Z[j][k]
                                if rhs is None or rhs.dtype != term.dtype:
                                    rhs = (Mx0[k] if rhs is None else rhs) + term
                                else:
                                    np.add(rhs, term, out=rhs)
                    g = bc_values[k] if bc_values is not None else None
                    rhs = self._impose(s, Mx0[k] if rhs is None else rhs, g, copy=rhs is None)
                    new.append(apply_blocks(s.solver(1.0, dt * sch.A[i][i]), rhs))
                Y = new
            if i < sch.stages - 1:
                later = range(i + 1, sch.stages)
                if any(sch.A[r][i] for r in later):
                    LY.append([s.linear(y) for s, y in zip(self.systems, Y)])
                else:
                    LY.append(None)
                if i == 0 and N0 is not None:
                    NY.append(N0)
                elif any(sch.Ahat[r][i] for r in later):
                    NY.append(self.explicit(Y, t + sch.c[i] * dt))
                else:
                    NY.append(None)
        return Y
