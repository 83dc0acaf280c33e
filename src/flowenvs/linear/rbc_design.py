"""LQG design of one convection mode on the DNS's own discrete model
(:func:`flowenvs.linear.rbc.discrete_model`): LQR and Kalman gains, reduced-order models,
the closed loop, and a memoised design (used by :class:`flowenvs.controllers.LQGController`
and :mod:`flowenvs.robustness`).  Measured behaviour of the designs: docs/linear-models.md.

Per mode (state ``s_j`` at the start of env step ``j``, wall input ``u_j``, sensors
``y_j = C s_j``, the observation that comes with ``s_j``):

* regulator: ``u_j = -K s_j`` minimising ``sum_j s_j^T Q s_j + gamma |u_j|^2`` with
  ``Q`` the theta energy ``int_0^1 |theta|^2 dz`` of the mode at the start of the
  interval (``weight="theta"``, the default) or the sensor outputs ``C^T C``
  (``weight="outputs"``); ``K`` from :func:`scipy.linalg.solve_discrete_are`.
* estimator: a stationary Kalman filter in the "current" (filtered) form,

      s^-_j = A s_{j-1} + B u_{j-1},        s_j = s^-_j + L (y_j - C s^-_j),

  designed for process noise entering with the input, covariance
  ``beta B B^T + reg I`` (loop transfer recovery at the plant input as beta grows; the
  ``reg I`` keeps the Riccati equation well posed) and unit sensor noise (identity).
  ``L = P C^T (C P C^T + I)^{-1}`` with ``P`` the a-priori covariance (so the gain of the
  predictor form, the ``L`` of ``control.dlqe``, is ``A L``).

The model is real and depends on |k| only (a complex Fourier coefficient is two copies,
real and imaginary parts), so in 3D one design serves every mode of the same |k|.

Prescribed degree of stability (``decay_rate``; the controller's default is 20 per
diffusion time): both Riccati equations are solved for ``exp(a dt_c) A``, so every
regulator and estimator pole decays at least as ``exp(-a t)``; without it the nearly
neutral modes stay slow (docs/linear-models.md, "LQG design").

Reduced-order compensators, two kinds (Appendix B of the seed).  In Chebyshev modes
(``model_nz=M``): the design model is the same discretisation on ``M`` Chebyshev points
instead of the plant's ``nz`` (``4 M - 11`` states per |k| with SBDF2 instead of
``4 nz - 11``; how small ``M`` may be: docs/linear-models.md).  By
projection (``order=r``): each mode's discrete
model is cut to ``r`` real states by a projection ``s ~ T s_r``, ``s_r = W s`` (``W T = I``)
before the design, ``A_r = W A T``, ``B_r = W B``, ``C_r = C T``, ``Q_r = T^T Q T`` (and the
start-up maps alike); the compensator is designed on the reduced model and runs against
the full DNS.  Unstable modes (``|lambda_d| >= 1``) are always kept exactly, so ``r`` is
raised to their number if it is smaller.  See :func:`reduce_model`:

* ``reduction="modal"``: modal truncation, keeping the eigenmodes of largest score
  ``sigma_i = |b_i| |c_i| / |lambda_i|`` (Appendix B, eq. 19), with ``b_i``, ``c_i`` the
  input and output directions of mode ``i`` (rows of ``V^-1 B``, columns of ``C V``) and
  ``lambda_i = log(lambda_d,i) / dt_c`` the continuous-time rate of the discrete
  eigenvalue ``lambda_d,i`` (``dt_c`` the control interval; ``lambda_d = 0``, e.g. the
  held-input state or a spurious multistep root, scores 0).  Complex pairs are kept
  together (so ``r`` may grow by one).
* ``reduction="balanced"``: the unstable part is split off exactly (ordered real Schur
  form and a Sylvester equation: a block-diagonal similarity) and the stable part is
  cut by discrete-time square-root balanced truncation (its Hankel singular values;
  the same result as slycot's ``ab09md``, which python-control's ``balred`` calls; we do
  it here because ``balred`` 0.10 treats every system as continuous-time and returns no
  projection, which the start-up maps and the theta-energy weight need).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from .rbc_statespace import DiscreteModel, discrete_model

__all__ = ["ModeDesign", "design_mode", "cached_design", "dlqr_gain", "kalman_gain", "reduce_model",
           "closed_loop_matrix", "REDUCTIONS", "LocalLawDesign", "local_law_growth", "stencil_gains",
           "design_local_law", "design_stencil_law"]


# ----------------------------------------------------------------------------- gains
def dlqr_gain(A, B, Q, R):
    """Discrete LQR: ``K = (R + B^T P B)^{-1} B^T P A`` with ``P`` the stabilising
    solution of the DARE; the law ``u = -K x`` minimises ``sum x^T Q x + u^T R u``.
    Returns ``(K, P)``."""
    R = np.atleast_2d(R)
    P = scipy.linalg.solve_discrete_are(A, B, Q, R)
    K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    return K, P


def kalman_gain(A, C, W, V):
    """Stationary Kalman filter of ``x+ = A x + w``, ``y = C x + v`` (covariances W, V).

    Returns ``(L, P)``: ``P`` the a-priori (one-step prediction) error covariance and
    ``L = P C^T (C P C^T + V)^{-1}`` the gain of the measurement update
    ``x_j = x^-_j + L (y_j - C x^-_j)``.
    """
    V = np.atleast_2d(V)
    P = scipy.linalg.solve_discrete_are(A.T, C.T, W, V)
    L = np.linalg.solve(C @ P @ C.T + V, C @ P).T
    return L, P


@dataclass(frozen=True)
class ModeDesign:
    """LQG design of one |k|: the model and its gains (see :func:`design_mode`)."""

    model: DiscreteModel
    K: np.ndarray
    L: np.ndarray
    P_lqr: np.ndarray = field(repr=False)
    P_kf: np.ndarray = field(repr=False)
    gamma: float = 0.1
    beta: float = 1e3
    decay_rate: float = 0.0
    projection: tuple | None = field(default=None, repr=False)  # (T, W) of a reduced model

    @property
    def k(self) -> float:
        return self.model.k

    def closed_loop_eigenvalues(self) -> tuple[np.ndarray, np.ndarray]:
        """Eigenvalues of ``A - B K`` (regulator) and ``A - L C A`` (current estimator)."""
        m = self.model
        return np.linalg.eigvals(m.A - m.B @ self.K), np.linalg.eigvals(m.A - self.L @ m.C @ m.A)


def design_mode(model: DiscreteModel, gamma=0.1, beta=1e3, *, weight="theta", reg=1e-6, decay_rate=0.0) -> ModeDesign:
    """LQR and Kalman gains of one discrete-time mode model.

    Parameters
    ----------
    model : DiscreteModel
    gamma : float
        Control weight (> 0) against the state weight.
    beta : float
        Weight (>= 0) of the process noise entering through ``B`` (loop transfer recovery).
    weight : "theta" or "outputs"
        State weight: the theta energy of the mode, or the sum of squared sensor outputs.
    reg : float
        Process-noise regularisation ``reg I`` (> 0).
    decay_rate : float
        Prescribed degree of stability ``a >= 0`` (1 / diffusion time): both Riccati
        equations are solved for ``exp(a dt_c) A`` (and ``exp(a dt_c) B``), which puts
        every regulator and estimator pole inside the circle of radius ``exp(-a dt_c)``
        (Anderson & Moore, "Optimal Control", section 3.5).  0 is the plain design.
    """
    if not gamma > 0:
        raise ValueError(f"gamma must be positive, got {gamma!r}")
    if not beta >= 0:
        raise ValueError(f"beta must be non-negative, got {beta!r}")
    if not reg > 0:
        raise ValueError(f"reg must be positive, got {reg!r}")
    A, B, C = model.A, model.B, model.C
    if not (np.isfinite(decay_rate) and decay_rate >= 0):
        raise ValueError(f"decay_rate must be non-negative, got {decay_rate!r}")
    rho = float(np.exp(decay_rate * model.control_dt))
    if weight == "theta":
        Q = model.Q_theta
    elif weight == "outputs":
        Q = C.T @ C
    else:
        raise ValueError(f"weight must be 'theta' or 'outputs', got {weight!r}")
    Q = 0.5 * (Q + Q.T)
    K, Pc = dlqr_gain(rho * A, rho * B, Q, gamma * np.eye(B.shape[1]))
    W = beta * (B @ B.T) + reg * np.eye(A.shape[0])
    L, Pf = kalman_gain(rho * A, C, rho**2 * W, np.eye(C.shape[0]))
    return ModeDesign(
        model=model, K=K, L=L, P_lqr=Pc, P_kf=Pf, gamma=float(gamma), beta=float(beta), decay_rate=float(decay_rate)
    )


# ----------------------------------------------------------------------------- reduction
REDUCTIONS = ("modal", "balanced")
_MODAL_SCORE = "log"


def _real_basis(V, Winv, idx):
    """Real right basis ``T`` and left ``W`` (``W T = I``) of the span of the eigenvectors
    ``V[:, idx]`` (closed under conjugation), from the oblique projector ``V_S Winv_S``."""
    P = (V[:, idx] @ Winv[idx, :]).real
    cols = []
    for i in idx:
        v = V[:, i]
        if abs(v.imag).max() <= 1e-12 * abs(v).max():
            cols.append(v.real)
        elif not any(np.allclose(v.conj(), V[:, j]) for j in idx if j < i):
            cols += [v.real, v.imag]
    T, _ = np.linalg.qr(np.array(cols).T)
    return T, np.linalg.pinv(T) @ P


def _sqrtm_psd(X):
    w, U = np.linalg.eigh(0.5 * (X + X.T))
    return U * np.sqrt(np.clip(w, 0.0, None))


def reduce_model(model: DiscreteModel, order: int, method: str = "modal"):
    """Reduced-order model of one mode: ``(reduced, T, W, info)``.

    ``reduced`` is ``model`` with ``A, B, C, A_start, B_start, Q_theta`` replaced by
    ``W A T, W B, C T, W A_start T, W B_start, T^T Q_theta T`` (``W T = I``; ``nodal``
    and ``from_nodal`` of it do not apply).  Every unstable eigenvalue (``|lambda| >= 1``)
    is kept exactly; ``order`` is raised to their number if smaller.  ``method``:

    ``"modal"``
        keep the eigenmodes of largest ``sigma_i = |b_i| |c_i| / |lambda_i|`` (Appendix B,
        eq. 19) with ``lambda_i = log(lambda_d,i) / dt_c`` (the continuous-time rate of the
        discrete eigenvalue); conjugate pairs stay together (the order may grow by one).
        ``info["score"]`` holds the scores (by decreasing score), ``info["kept"]`` the
        eigenvalues kept.
    ``"balanced"``
        unstable part kept exactly (block-diagonal similarity from the ordered real Schur
        form), stable part cut by square-root balanced truncation (discrete Lyapunov
        Gramians); ``info["hsv"]`` holds the stable part's Hankel singular values.
    """
    if isinstance(order, bool) or int(order) != order or order < 1:
        raise ValueError(f"order must be a positive integer, got {order!r}")
    order = int(order)
    if method not in REDUCTIONS:
        raise ValueError(f"reduction must be one of {REDUCTIONS}, got {method!r}")
    A, B, C = model.A, model.B, model.C
    n = A.shape[0]
    info = {}
    if order >= n:
        T, W = np.eye(n), np.eye(n)
    elif method == "modal":
        # the fluid part s_f (history levels) and the held wall value g (last q states):
        # s_f+ = A_ff s_f + A_fg g + B_f u, g+ = u; modes of A_ff, g kept exactly
        q = model.F.shape[1] if model.history * model.Z.shape[1] + model.F.shape[1] == n else 0
        nf = n - q
        Aff = A[:nf, :nf]
        lam, V = np.linalg.eig(Aff)
        Vi = np.linalg.inv(V)
        Bin = np.hstack([A[:nf, nf:], B[:nf]])  # inputs of the fluid part: g and u
        b = np.linalg.norm(Vi @ Bin, axis=1)
        c = np.linalg.norm(C[:, :nf] @ V, axis=0)
        with np.errstate(divide="ignore"):
            if _MODAL_SCORE == "log":
                rate = np.abs(np.log(lam.astype(complex))) / model.control_dt
            else:
                rate = np.abs(1.0 - lam) / model.control_dt
            score = np.where(np.abs(lam) > 0, b * c / np.where(rate > 0, rate, np.inf), 0.0)
        unstable = np.abs(lam) >= 1.0
        rank = np.lexsort((-score, ~unstable))  # unstable first, then by score
        kept = []
        for i in rank:
            if len(kept) >= max(order - q, int(unstable.sum())):
                break
            if i in kept:
                continue
            kept.append(int(i))
            if abs(lam[i].imag) > 1e-12 * max(1.0, abs(lam[i])):  # add the conjugate
                j = int(np.argmin(np.abs(lam - lam[i].conj()) + (np.arange(nf) == i)))
                kept.append(j)
        Tf, Wf = _real_basis(V, Vi, kept)
        T = scipy.linalg.block_diag(Tf, np.eye(q))
        W = scipy.linalg.block_diag(Wf, np.eye(q))
        info = dict(score=score[rank], kept=lam[kept])
    else:
        Tq, Q, nu = scipy.linalg.schur(A, output="real", sort=lambda x, y: np.hypot(x, y) >= 1.0)
        X = scipy.linalg.solve_sylvester(Tq[:nu, :nu], -Tq[nu:, nu:], -Tq[:nu, nu:]) if nu else np.zeros((0, n))
        S = np.eye(n)
        S[:nu, nu:] = X
        Si = np.eye(n)
        Si[:nu, nu:] = -X
        V, Vi = Q @ S, Si @ Q.T
        Vu, Wu, Vs, Ws = V[:, :nu], Vi[:nu], V[:, nu:], Vi[nu:]
        As, Bs, Cs = Ws @ A @ Vs, Ws @ B, C @ Vs
        Gc = scipy.linalg.solve_discrete_lyapunov(As, Bs @ Bs.T)
        Go = scipy.linalg.solve_discrete_lyapunov(As.T, Cs.T @ Cs)
        Lc, Lo = _sqrtm_psd(Gc), _sqrtm_psd(Go)
        U, hsv, Vt = np.linalg.svd(Lo.T @ Lc)
        r = max(0, min(order - nu, int(np.sum(hsv > 1e-14 * hsv[0]))))
        sq = 1.0 / np.sqrt(hsv[:r])
        Tb = Lc @ Vt[:r].T * sq
        Wb = (sq[:, None] * U[:, :r].T) @ Lo.T
        T = np.hstack([Vu, Vs @ Tb])
        W = np.vstack([Wu, Wb @ Ws])
        info = dict(hsv=hsv, n_unstable=nu)
    red = dataclasses.replace(
        model, A=W @ A @ T, B=W @ B, C=C @ T, Q_theta=T.T @ model.Q_theta @ T,
        A_start=tuple(W @ a @ T for a in model.A_start), B_start=tuple(W @ b for b in model.B_start),
    )
    return red, T, W, info


def closed_loop_matrix(plant: DiscreteModel, design: ModeDesign) -> np.ndarray:
    """Steady closed-loop map of one mode: plant ``plant`` (any Ra) with the compensator
    ``design`` (full or reduced order), state ``[s_j; s^-_j]`` (plant state, a-priori
    estimate) from one env step to the next:

        y_j = C s_j,  s_j^+ = s^-_j + L (y_j - C_c s^-_j),  u_j = -K s_j^+,
        s_{j+1} = A s_j + B u_j,  s^-_{j+1} = A_c s_j^+ + B_c u_j.

    The loop is linearly stable iff its spectral radius is below 1.
    """
    m = design.model
    A, B, C = plant.A, plant.B, plant.C
    Ac, Bc, Cc, K, L = m.A, m.B, m.C, design.K, design.L
    r = Ac.shape[0]
    E = np.eye(r) - L @ Cc  # s^+ = E s^- + L C s
    U_s, U_e = -K @ L @ C, -K @ E  # u = U_s s + U_e s^-
    top = np.hstack([A + B @ U_s, B @ U_e])
    bot = np.hstack([Ac @ L @ C + Bc @ U_s, Ac @ E + Bc @ U_e])
    return np.vstack([top, bot])


_DESIGNS: dict = {}


def cached_design(
    Ra, Pr, k, nz, dt, scheme, N, heights, gamma, beta, weight, reg, decay_rate, order=None, reduction="modal",
    *, walls="lower", wall_lower=None, wall_upper=None, actuator_lag=None,
) -> ModeDesign:
    """:func:`design_mode` of :func:`discrete_model` (reduced to ``order`` states by
    :func:`reduce_model` if given), memoised per arguments (in memory).  The keyword
    arguments ``walls``, ``wall_lower``, ``wall_upper``, ``actuator_lag`` are passed to
    :func:`discrete_model` (a compensator that knows the finite walls / the lag, or that
    drives both walls); the defaults give the envs' design."""
    walls = (walls,) if isinstance(walls, str) else tuple(walls)
    wall_lower = None if wall_lower is None else tuple(float(v) for v in wall_lower)
    wall_upper = None if wall_upper is None else tuple(float(v) for v in wall_upper)
    key = (Ra, Pr, round(k, 12), nz, dt, scheme, N, heights, gamma, beta, weight, reg, decay_rate, order, reduction)
    if walls != ("lower",) or wall_lower is not None or wall_upper is not None or actuator_lag is not None:
        key = key + (walls, wall_lower, wall_upper, actuator_lag)
    d = _DESIGNS.get(key)
    if d is None:
        if len(_DESIGNS) > 512:
            _DESIGNS.clear()
        model = discrete_model(
            Ra, Pr, k, nz, dt, scheme, N, sensor_heights=heights, walls=walls,
            wall_lower=wall_lower, wall_upper=wall_upper, actuator_lag=actuator_lag,
        )
        proj = None
        if order is not None:
            model, T, W, _ = reduce_model(model, order, reduction)
            proj = (T, W)
        d = design_mode(model, gamma, beta, weight=weight, reg=reg, decay_rate=decay_rate)
        d = _DESIGNS[key] = dataclasses.replace(d, projection=proj)
    return d


# ----------------------------------------------------------------------------- static local law
@dataclass(frozen=True)
class LocalLawDesign:
    """A static output feedback ``u = -gains . y`` (one gain per sensor output, the same at
    every wavenumber) designed by :func:`design_local_law`, or a symmetric stencil of such
    gains over neighbouring points (``gains`` of shape ``(n_out, window)``) by
    :func:`design_stencil_law`: its gains, the largest closed-loop growth rate over the design
    models (``sigma_max``, 1 / diffusion time) and the rate of each model (``sigma``, in their
    order)."""

    gains: np.ndarray
    sigma_max: float
    sigma: np.ndarray = field(repr=False)


def local_law_growth(models, gains, dt_env: float) -> np.ndarray:
    """Closed-loop growth rate (1 / diffusion time) of each discrete mode model in ``models``
    under the static law ``u_j = -gains . y_j``: ``log |lambda|_max / dt_env`` of
    ``A - B gains C``, with ``dt_env`` the model's interval (solver step times control
    interval).  A law that is the same at every horizontal point (the pointwise law
    ``theta_c(x) = -sum_i gains_i theta(x, z_i)``) is this law at every resolved wavenumber.
    ``gains`` of shape ``(len(models), n_out)`` give each model its own (complex) gains: a law
    that also reads the neighbouring points (a stencil) acts on the mode ``exp(i k x)`` with the
    gains ``sum_o K_o exp(i k o dx)`` (:func:`stencil_gains`)."""
    g = np.asarray(gains)
    g = g.astype(complex if np.iscomplexobj(g) else float)
    per_model = g.ndim == 2 and g.shape[0] == len(models)
    if not (g.ndim == 1 or per_model):
        raise ValueError(f"gains must be (n_out,) or (len(models), n_out), got {g.shape} for {len(models)} models")
    out = []
    for j, m in enumerate(models):
        gj = (g[j] if per_model else g)[None, :]
        if m.B.shape[1] != 1 or m.C.shape[0] != gj.shape[1]:
            raise ValueError(f"a one-input model with {gj.shape[1]} outputs is needed, got B {m.B.shape}, C {m.C.shape}")
        lam = np.abs(np.linalg.eigvals(m.A - m.B @ gj @ m.C)).max()
        out.append(np.log(lam) / dt_env if lam > 0 else -np.inf)
    return np.array(out)


def stencil_gains(K, ks, dx: float) -> np.ndarray:
    """The gains at each wavenumber of a local law that reads ``w`` neighbouring points: ``K``
    of shape ``(n_out, w)`` (``K[:, h + o]`` the gains on the readings ``o`` points to the right,
    ``h = w // 2``), ``ks`` the wavenumbers (1/d), ``dx`` the spacing of the points (d).  Returns
    ``(len(ks), n_out)``: ``sum_o K[:, h + o] exp(i k o dx)``, real for a stencil symmetric about
    its centre; for window 1 the gains themselves at every k."""
    K = np.asarray(K, dtype=float)
    if K.ndim != 2 or K.shape[1] % 2 == 0:
        raise ValueError(f"a stencil of shape (n_out, odd window) is needed, got {K.shape}")
    h = K.shape[1] // 2
    phase = np.exp(1j * np.outer(np.asarray(ks, dtype=float), np.arange(-h, h + 1)) * float(dx))  # (k, w)
    g = phase @ K.T
    return g.real.copy() if np.allclose(K, K[:, ::-1]) else g


def design_local_law(models, dt_env: float, starts=None, maxiter: int = 400) -> LocalLawDesign:
    """The static local law of smallest worst-case growth: the gains minimising the largest
    closed-loop growth rate (:func:`local_law_growth`) over ``models`` (one per resolved
    wavenumber), by Nelder-Mead from each of ``starts`` (default, three outputs: (10, 30,
    12) and (20, 60, 20); otherwise all 10 and all 30), the best end kept.  A minimax of a
    nonsmooth function: a local optimum, not a proof that no better law exists."""
    from scipy.optimize import minimize

    n_out = models[0].C.shape[0]
    if starts is None:
        starts = [(10.0, 30.0, 12.0), (20.0, 60.0, 20.0)] if n_out == 3 else [(10.0,) * n_out, (30.0,) * n_out]
    best = None
    for x0 in starts:
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (n_out,):
            raise ValueError(f"each start needs {n_out} gains (one per output), got {tuple(x0)}")
        r = minimize(lambda g: local_law_growth(models, g, dt_env).max(), x0, method="Nelder-Mead",
                     options=dict(maxiter=int(maxiter), xatol=1e-2, fatol=1e-2))
        if best is None or r.fun < best.fun:
            best = r
    sig = local_law_growth(models, best.x, dt_env)
    return LocalLawDesign(gains=np.asarray(best.x, dtype=float), sigma_max=float(sig.max()), sigma=sig)


def design_stencil_law(models, ks, dx: float, dt_env: float, window: int, starts, maxiter: int = 300) -> LocalLawDesign:
    """The static local law of ``window`` neighbouring points, symmetric about its own point, of
    smallest worst-case growth: the stencil ``K`` (``(n_out, window)``, ``K[:, h + o] = K[:, h - o]``)
    minimising the largest closed-loop growth rate over ``models`` (one per wavenumber of ``ks``,
    1/d; the points ``dx`` apart), whose gains at each k are :func:`stencil_gains` (real).  From each
    of ``starts`` (window-1 gains ``(n_out,)``, placed at the centre, or stencils ``(n_out, w)`` of
    at most ``window`` points, their symmetric part), by BFGS on a smooth maximum of the rates
    (``tau log sum exp(sigma / tau)``, tau = 3, 1, 0.3 per diffusion time) and then Nelder-Mead on
    the maximum itself, the best end kept.  As :func:`design_local_law`: a local optimum of a
    nonsmooth minimax, not a proof that no better stencil exists."""
    from scipy.optimize import minimize
    from scipy.special import logsumexp

    window = int(window)
    if window < 3 or window % 2 == 0:
        raise ValueError(f"a stencil law needs an odd window of at least 3 points, got {window!r}")
    h = window // 2
    n_out = models[0].C.shape[0]
    ks = np.asarray(ks, dtype=float)
    if ks.shape != (len(models),):
        raise ValueError(f"one wavenumber per model is needed, got {ks.shape} for {len(models)} models")

    def stencil(p):
        q = np.asarray(p, dtype=float).reshape(n_out, h + 1)  # own, then 1, 2, ... points away
        return np.concatenate([q[:, :0:-1], q], axis=1)

    def rates(p):
        return local_law_growth(models, stencil_gains(stencil(p), ks, dx), dt_env)

    best = None
    for x0 in starts:
        x0 = np.asarray(x0, dtype=float)
        p = np.zeros((n_out, h + 1))
        if x0.shape == (n_out,):
            p[:, 0] = x0
        elif x0.ndim == 2 and x0.shape[0] == n_out and x0.shape[1] % 2 == 1 and x0.shape[1] <= window:
            s = 0.5 * (x0 + x0[:, ::-1])
            p[:, : x0.shape[1] // 2 + 1] = s[:, x0.shape[1] // 2:]
        else:
            raise ValueError(f"each start needs {n_out} gains or an ({n_out}, w) stencil of odd w <= {window}, "
                             f"got the shape {x0.shape}")
        x = p.ravel()
        for tau in (3.0, 1.0, 0.3):
            x = minimize(lambda y, t=tau: t * logsumexp(rates(y) / t), x, method="BFGS",
                         options=dict(maxiter=int(maxiter))).x
        r = minimize(lambda y: rates(y).max(), x, method="Nelder-Mead",
                     options=dict(maxiter=20 * int(maxiter), xatol=1e-3, fatol=1e-3))
        if best is None or r.fun < best.fun:
            best = r
    sig = rates(best.x)
    return LocalLawDesign(gains=stencil(best.x), sigma_max=float(sig.max()), sigma=sig)
