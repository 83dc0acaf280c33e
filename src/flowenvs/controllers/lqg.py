"""LQG compensator for Rayleigh-Benard convection, designed on the DNS's own discretisation.

Or & Speyer's controller, one wavenumber at a time.  For every horizontal mode that
both the actuator grid and the sensor grid resolve, the plant is the discrete-time
model of :func:`flowenvs.linear.rbc.discrete_model`: the DNS's linear step (same
``nz``, ``dt``, time scheme, sensor heights) composed over one env step of
``control_interval`` solver steps with the wall temperature held, its multistep
history in the state and the scheme's start-up step after every reset.  With a
small-amplitude plant, model and DNS agree to round-off.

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

Prescribed degree of stability (``decay_rate``, default 20 per diffusion time): both
Riccati equations are solved for ``exp(a dt_c) A``, so every regulator and estimator
pole decays at least as ``exp(-a t)``.  Why: the plain design (``decay_rate=0``)
leaves the nearly neutral modes slow (at Ra = 1e4, nz = 33: k = 9, open loop -0.7,
closed loop -7.5 per diffusion time; k = 1, -10.5), so Nu - 1 creeps below 1e-3 only
at t = 0.43 in ``RBCSuppress-v0``, and on a coarse actuator grid (``n_act = 16``, the 3D
default) the loop locks into a saturated state and never suppresses the rolls.  With
``decay_rate`` 10 to 40 both suppress (Nu - 1 < 1e-3 by t = 0.3).

The horizontal-mean mode (k = 0): by default (``mean_mode="zero"``) it is not
actuated, i.e. the action has zero mean (the env's ``zero_mean_action`` removes the
mean anyway); the mean temperature relaxes by diffusion once convection stops.
``mean_mode="lqg"`` (only for an env with ``zero_mean_action=False``) adds a separate
LQG design on the mean profile (uniform wall temperature, theta-energy weight).  It
also suppresses, but Nu converges more slowly (uniform heating moves Nu directly), so
it is not the default.

One call of :meth:`LQGController.predict`: FFT of each sensor plane (band-limited
coefficients of the observation grid) -> per-mode estimator update -> ``u = -K s`` ->
wall temperature coefficients -> values at the ``n_act`` actuator points (the inverse
transform) / theta_max -> into [-1, 1].  Saturation: the rolls demand more than
theta_max at first (the default 2D and 3D runs saturate for about the first 0.05
diffusion times).  The demand is clipped pointwise (``saturation="clip"``, default) or
the whole pattern scaled into the box (``"scale"``); either way the estimator is fed
the wall temperature the env will apply (the coefficients of the clipped float32
action, mean removed as the env does), so it stays consistent with the plant
(observer-based anti-windup).  ``saturated`` records which members hit the bound.

The estimator memory is kept per batch member and restarted (prior mean zero, the
start-up model of the first interval) where ``episode_start`` is true.

Reduced-order compensators, two kinds (Appendix B of the seed).  In Chebyshev modes
(``model_nz=M``): the design model is the same discretisation on ``M`` Chebyshev points
instead of the plant's ``nz`` (``4 M - 11`` states per |k| with SBDF2 instead of
``4 nz - 11``); in RBCSuppress-v0 (nz = 33, Ra = 1e4) ``M = 8`` suppresses as the full
order, ``M = 7`` too, ``M = 6`` fails (the seed: at least 8 modes are needed).  By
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

from ..core.fourier import FourierGrid
from ..core.imex import apply_blocks
from ..linear.rbc import _MIN_NZ_MODEL, DiscreteModel, discrete_model
from .base import Controller

__all__ = ["LQGController", "ScheduledLQG", "ModeDesign", "design_mode", "cached_design", "dlqr_gain", "kalman_gain", "reduce_model", "closed_loop_matrix"]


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


# ----------------------------------------------------------------------------- controller
class _Group:
    """Modes sharing a state dimension, their stacked matrices and estimator memory."""

    def __init__(self, modes, designs):
        self.modes = np.asarray(modes, dtype=int)  # flat plant-mode indices
        self.designs = designs
        stack = lambda f: np.ascontiguousarray(np.stack([f(d) for d in designs]))  # noqa: E731
        self.A = stack(lambda d: d.model.A)
        self.B = stack(lambda d: d.model.B[:, 0])[..., None]
        self.C = stack(lambda d: d.model.C)
        self.K = stack(lambda d: d.K)
        self.L = stack(lambda d: d.L)
        n_start = len(designs[0].model.A_start)
        self.A_start = [stack(lambda d, i=i: d.model.A_start[i]) for i in range(n_start)]
        self.B_start = [stack(lambda d, i=i: d.model.B_start[i][:, 0])[..., None] for i in range(n_start)]
        self.ns = self.A.shape[-1]
        self.prior = None  # (batch, modes, ns) complex: a-priori estimates
        self.count = None  # env steps since the member's reset

    def reset(self, batch, members=None):
        if self.prior is None or self.prior.shape[0] != batch:
            self.prior = np.zeros((batch, len(self.modes), self.ns), dtype=complex)
            self.count = np.zeros(batch, dtype=int)
        elif members is not None:
            self.prior[members] = 0.0
            self.count[members] = 0

    def update(self, y):
        """Measurement update with sensor coefficients ``y`` (batch, modes, planes);
        returns the wall coefficients ``-K s`` (batch, modes) and keeps ``s``."""
        s = self.prior
        innov = y - apply_blocks(self.C, s)
        self.post = s + apply_blocks(self.L, innov)
        return -apply_blocks(self.K, self.post)[..., 0]

    def predict(self, u_applied):
        """Time update with the applied wall coefficients (batch, modes)."""
        u = u_applied[..., None]
        new = apply_blocks(self.A, self.post) + apply_blocks(self.B, u)
        for i in range(len(self.A_start)):
            sel = self.count == i
            if sel.any():
                new[sel] = (apply_blocks(self.A_start[i], self.post[sel]) + apply_blocks(self.B_start[i], u[sel]))
        self.prior = new
        self.count = self.count + 1


class LQGController(Controller):
    """Per-wavenumber discrete-time LQG of the RBC suppression envs.

    See the module docstring for the design.  Build it with :meth:`from_env`; the
    constructor takes the env's parameters explicitly.

    Parameters
    ----------
    params : flowenvs.physics.rbc.RBCParams
        The plant's parameters (grid, ``dt``, scheme, sensor heights, Ra, Pr).
    control_interval : int
        Solver steps per env step.
    theta_max : float
        Wall temperature of an action of 1.
    n_act, n_obs : int
        Actuator and sensor points per direction.
    zero_mean_action : bool
        Whether the env removes the mean of the wall temperature.
    gamma, beta : float
        Control weight of the LQR and process-noise weight of the Kalman filter.
    Ra_design, Pr_design : float, optional
        Design point (default the plant's Ra, Pr).
    weight : "theta" or "outputs"
        LQR state weight (theta energy of the mode, or its squared sensor outputs).
    mean_mode : "zero" or "lqg"
        The horizontal-mean mode: not actuated (zero mean action, the default) or a
        separate LQG design on the mean temperature profile (needs an env that applies
        the mean, ``zero_mean_action=False``).
    reg : float
        Process-noise regularisation of the Kalman filter.
    decay_rate : float
        Prescribed degree of stability of both Riccati designs, in 1 / diffusion time
        (see :func:`design_mode`); default 20.
    model_nz : int, optional
        Chebyshev points of the design model (default: the plant's ``nz``).  A smaller
        value gives the reduced-order compensator of Appendix B counted in Chebyshev
        modes: the model is the same discretisation on a coarser wall-normal grid (so
        ``2 model_nz`` nodal values of w and theta, fewer states per |k|), and the
        compensator designed on it runs against the full DNS.
    order : int, optional
        Reduced-order compensator: the number of real states per |k| of the design model
        (default None: the full DNS-exact model); see :func:`reduce_model`.  The unstable
        modes are always kept.
    reduction : "modal" or "balanced"
        The reduction of ``order`` (modal truncation by the score of Appendix B eq. 19, or
        balanced truncation of the stable part).
    saturation : "clip" or "scale"
        How a demand beyond theta_max is brought into the action box: pointwise clipping
        (default) or scaling the whole wall pattern down (same shape).  Either way the
        estimator is fed the wall temperature actually applied.
    design_walls : "plant" or "isothermal"
        With finite walls in ``params`` (``RBCParams.wall_lower`` / ``wall_upper``): design
        for them ("plant", default: the report's C3 compensator) or for isothermal walls
        ("isothermal": C1).  No effect on an isothermal plant.
    actuator_lag : float, optional
        Actuator time constant ``tau_d = 1 / omega_d`` (diffusion times) the design model
        includes (:func:`flowenvs.linear.rbc.discrete_model`); default None (no lag).  The
        estimator is then fed the command, the lag being part of its model.

    Attributes
    ----------
    modes : ndarray of int
        Flat plant-mode indices controlled (the mean mode 0 included if designed).
    designs : dict
        ``|k|^2 (rounded) -> ModeDesign``.
    saturated : ndarray of bool
        Per batch member, whether the last action hit the bound (before clipping).
    """

    def __init__(
        self, params, control_interval, theta_max, n_act, n_obs, zero_mean_action=False, *,
        gamma=0.1, beta=1e3, Ra_design=None, Pr_design=None, weight="theta", mean_mode="zero", reg=1e-6,
        decay_rate=20.0, saturation="clip", order=None, reduction="modal", model_nz=None,
        design_walls="plant", actuator_lag=None,
    ):
        if not theta_max > 0:
            raise ValueError(f"theta_max must be positive, got {theta_max!r}")
        if mean_mode not in ("lqg", "zero"):
            raise ValueError(f"mean_mode must be 'zero' or 'lqg', got {mean_mode!r}")
        if mean_mode == "lqg" and zero_mean_action:
            raise ValueError("mean_mode='lqg' needs an env without zero_mean_action (the mean is not actuated)")
        if order is not None and (isinstance(order, bool) or int(order) != order or order < 1):
            raise ValueError(f"order must be None or a positive integer, got {order!r}")
        if reduction not in REDUCTIONS:
            raise ValueError(f"reduction must be one of {REDUCTIONS}, got {reduction!r}")
        if model_nz is not None and (isinstance(model_nz, bool) or int(model_nz) != model_nz or model_nz < _MIN_NZ_MODEL):
            raise ValueError(f"model_nz must be None or an integer >= {_MIN_NZ_MODEL}, got {model_nz!r}")
        self.model_nz = int(params.nz if model_nz is None else model_nz)
        self.order = None if order is None else int(order)
        self.reduction = reduction
        if saturation not in ("clip", "scale"):
            raise ValueError(f"saturation must be 'clip' or 'scale', got {saturation!r}")
        self.params = p = params
        if design_walls not in ("plant", "isothermal"):
            raise ValueError(f"design_walls must be 'plant' or 'isothermal', got {design_walls!r}")
        self.design_walls = design_walls
        self.actuator_lag = None if actuator_lag is None else float(actuator_lag)
        if self.actuator_lag is not None and not (np.isfinite(self.actuator_lag) and self.actuator_lag > 0):
            raise ValueError(f"actuator_lag must be None or positive, got {actuator_lag!r}")
        use = design_walls == "plant"
        wl = getattr(p, "wall_lower", None) if use else None
        wu = getattr(p, "wall_upper", None) if use else None
        self.control_interval = int(control_interval)
        self.theta_max = float(theta_max)
        self.zero_mean_action = bool(zero_mean_action)
        self.mean_mode = mean_mode
        self.saturation = saturation
        self.gamma, self.beta, self.decay_rate = float(gamma), float(beta), float(decay_rate)
        self.Ra_design = float(p.Ra if Ra_design is None else Ra_design)
        self.Pr_design = float(p.Pr if Pr_design is None else Pr_design)
        self.weight = weight
        d = p.ndim
        if d == 2:
            self.fourier = FourierGrid((p.nx,), (p.Lx,), dealias=1.0)
        else:
            self.fourier = FourierGrid((p.ny, p.nx), (p.Ly, p.Lx), dealias=1.0)
        self.n_act, self.n_obs = int(n_act), int(n_obs)
        self.action_shape = (self.n_act,) * (d - 1)
        self.obs_shape = (len(p.sensor_heights),) + (self.n_obs,) * (d - 1)
        self._spatial = tuple(range(1, d))
        f = self.fourier
        resolved = self._resolved(self.action_shape) & self._resolved((self.n_obs,) * (d - 1))
        resolved = resolved.reshape(-1)
        resolved[0] = mean_mode == "lqg"
        self.modes = np.flatnonzero(resolved)
        k2 = f.K2.reshape(-1)
        self.designs: dict = {}
        groups: dict = {}
        for mi in self.modes:
            key = round(float(k2[mi]), 9)
            if key not in self.designs:
                self.designs[key] = cached_design(
                    self.Ra_design, self.Pr_design, float(np.sqrt(k2[mi])), self.model_nz, p.dt, p.scheme,
                    self.control_interval, tuple(p.sensor_heights), float(gamma), float(beta), weight,
                    float(reg), float(decay_rate), self.order, reduction,
                    wall_lower=wl, wall_upper=wu, actuator_lag=self.actuator_lag,
                )
            ds = self.designs[key]
            groups.setdefault(ds.model.n_states, []).append((mi, ds))
        self._groups = [_Group([m for m, _ in g], [ds for _, ds in g]) for g in groups.values()]
        self._batch = None
        self.saturated = np.zeros(0, dtype=bool)

    # ---------------------------------------------------------------- construction
    def _resolved(self, size):
        """Plant modes reproduced exactly by a band-limited round trip through ``size`` points."""
        f = self.fourier
        rng = np.random.default_rng(0)
        R = f.to_spectral(rng.standard_normal(f.n + (1,)), padded=False)[..., 0]
        R2 = f.from_values(f.values(R, size=size))
        return (np.abs(R) > 1e-12) & np.isclose(R2, R, rtol=1e-9, atol=1e-14)

    @classmethod
    def from_env(cls, env, gamma=0.1, beta=1e3, Ra_design=None, **kw):
        """Build from an RBC suppression env (single or vector, wrapped or not) and its
        public parameters: ``params`` (the plant's RBCParams) and ``config``
        (``control_interval``, ``theta_max``, ``n_act``, ``n_obs``, ``zero_mean_action``).
        Other keyword arguments as the constructor."""
        u = getattr(env, "unwrapped", env)
        cfg = u.config
        return cls(
            u.params, cfg.control_interval, cfg.theta_max, cfg.n_act, cfg.n_obs,
            getattr(cfg, "zero_mean_action", False), gamma=gamma, beta=beta, Ra_design=Ra_design, **kw,
        )

    # ---------------------------------------------------------------- running
    def reset(self, seed=None):
        """Forget the estimator memory of every member (the next call starts afresh)."""
        self._batch = None

    def _ensure(self, B, episode_start):
        if self._batch != B:
            self._batch = B
            for g in self._groups:
                g.prior = None
                g.reset(B)
            episode_start = np.ones(B, dtype=bool)
        if episode_start.any():
            for g in self._groups:
                g.reset(B, episode_start)

    def act(self, obs, episode_start):
        obs = np.asarray(obs, dtype=float)
        B = obs.shape[0]
        self._ensure(B, np.asarray(episode_start, dtype=bool))
        f = self.fourier
        yhat = f.from_values(obs).reshape(B, obs.shape[1], -1)  # (B, planes, modes)
        uhat = np.zeros((B, f.K2.size), dtype=complex)
        for g in self._groups:
            y = np.moveaxis(yhat[:, :, g.modes], 1, 2)  # (B, modes, planes)
            uhat[:, g.modes] = g.update(y)
        vals = f.values(uhat.reshape((B,) + f.mode_shape), size=self.action_shape) / self.theta_max
        peak = np.abs(vals).reshape(B, -1).max(axis=1)
        self.saturated = peak > 1.0
        if self.saturation == "scale":  # same shape, scaled into the box
            vals = vals * (1.0 / np.maximum(peak, 1.0)).reshape((B,) + (1,) * len(self.action_shape))
        action = np.clip(vals, -1.0, 1.0).astype(np.float32)
        # the wall temperature the env will apply (clipped, float32, mean removed)
        applied = action.astype(np.float64) * self.theta_max
        if self.zero_mean_action:
            applied = applied - applied.mean(axis=self._spatial, keepdims=True)
        ua = f.from_values(applied).reshape(B, -1)
        for g in self._groups:
            g.predict(ua[:, g.modes])
        return action

    # ---------------------------------------------------------------- diagnostics
    def estimate(self) -> dict:
        """Latest a-posteriori state estimates, ``flat mode index -> (batch, n_states)``."""
        out = {}
        for g in self._groups:
            post = getattr(g, "post", None)
            if post is None:
                continue
            for i, m in enumerate(g.modes):
                out[int(m)] = post[:, i]
        return out


# ----------------------------------------------------------------------------- scheduling
def _unit_map(design: ModeDesign, r: float) -> np.ndarray:
    """Map of a mode's (possibly reduced) state when the temperature unit changes from
    Delta T to r Delta T: theta / r at every history level, w and the held wall value
    unchanged (the plant keeps its imposed wall values; see ``RBCPlant.set_rayleigh``)."""
    m = design.model
    Z = m.Z
    n = Z.shape[0] // 2
    D = np.ones(2 * n)
    D[n:] = 1.0 / r
    blk = Z.T @ (D[:, None] * Z)
    h, mh = m.history, Z.shape[1]
    ns = h * mh + (m.B.shape[0] - h * mh if design.projection is None else m.F.shape[1])
    M = np.eye(ns)
    for lev in range(h):
        M[lev * mh:(lev + 1) * mh, lev * mh:(lev + 1) * mh] = blk
    if design.projection is not None:
        T, W = design.projection
        M = W @ M @ T
    return M


class ScheduledLQG(Controller):
    """Gain-scheduled LQG: a table of :class:`LQGController` designs over Ra.

    The scheduling variable is the Rayleigh number, an *announced* parameter: the env
    publishes it (``info["Ra"]``, and the schedule ``ra_schedule`` is part of its public
    config), and whoever runs the agent passes it on with :meth:`set_rayleigh`, exactly as
    an agent would read it.  The controller never looks at the plant.

    :meth:`set_rayleigh` picks the design of nearest ``log Ra`` and switches the gains
    ``K, L`` and the estimator model, keeping the estimator memory.  With ``rescale``
    (default) the estimate is converted to the new temperature unit (theta / r with
    r = Ra_new / Ra_old: the plant's Ra step is a step of Delta T, so the temperature
    perturbation in the new units is the old one over r); with ``restart`` (default) the
    estimator's next time update uses the start-up map (the plant restarts its multistep
    history at a Ra step).  All designs must share the controlled modes and state sizes
    (full-order designs always do).

    Parameters
    ----------
    controllers : sequence of LQGController
        One per design Rayleigh number (``Ra_design``), same env.
    Ra : float, optional
        The Rayleigh number now (default the first design's plant Ra).
    """

    def __init__(self, controllers, Ra=None):
        ctls = sorted(controllers, key=lambda c: c.Ra_design)
        if not ctls:
            raise ValueError("ScheduledLQG needs at least one LQGController")
        ref = ctls[0]
        for c in ctls[1:]:
            same = (
                c.obs_shape == ref.obs_shape and c.action_shape == ref.action_shape
                and np.array_equal(c.modes, ref.modes)
                and [g.ns for g in c._groups] == [g.ns for g in ref._groups]
                and all(np.array_equal(a.modes, b.modes) for a, b in zip(c._groups, ref._groups))
            )
            if not same:
                raise ValueError("all scheduled designs must share the env, modes and state sizes")
        if len({c.Ra_design for c in ctls}) != len(ctls):
            raise ValueError("design Rayleigh numbers must be distinct")
        self.controllers = ctls
        self.Ra_table = np.array([c.Ra_design for c in ctls])
        self.obs_shape, self.action_shape = ref.obs_shape, ref.action_shape
        self.Ra = float(ref.params.Ra if Ra is None else Ra)
        self.active = ctls[self._pick(self.Ra)]

    @classmethod
    def from_env(cls, env, Ra_table, **kw):
        """One :meth:`LQGController.from_env` per design Ra in ``Ra_table`` (other keyword
        arguments are passed on); the current Ra is the env's configured one."""
        u = getattr(env, "unwrapped", env)
        return cls([LQGController.from_env(env, Ra_design=float(R), **kw) for R in Ra_table], Ra=u.config.Ra)

    def _pick(self, Ra) -> int:
        return int(np.argmin(np.abs(np.log(self.Ra_table) - np.log(Ra))))

    @property
    def Ra_design(self) -> float:
        """Design Rayleigh number of the active gains."""
        return self.active.Ra_design

    @property
    def saturated(self):
        return self.active.saturated

    def set_rayleigh(self, Ra, *, rescale=True, restart=True) -> None:
        """Announce the plant's Rayleigh number ``Ra`` (after a step); switches the gains.
        A call with the current Ra does nothing."""
        Ra = float(Ra)
        if not (np.isfinite(Ra) and Ra > 0):
            raise ValueError(f"Ra must be positive and finite, got {Ra!r}")
        if Ra == self.Ra:
            return
        old, new = self.active, self.controllers[self._pick(Ra)]
        r = Ra / self.Ra
        if old._batch is not None:
            new._batch = old._batch
            for go, gn in zip(old._groups, new._groups):
                prior = go.prior.copy()
                if rescale:
                    for i, ds in enumerate(gn.designs):
                        prior[:, i] = prior[:, i] @ _unit_map(ds, r).T
                gn.prior, gn.count = prior, (np.zeros_like(go.count) if restart else go.count.copy())
                if hasattr(go, "post"):
                    gn.post = go.post
        self.active, self.Ra = new, Ra

    def reset(self, seed=None):
        for c in self.controllers:
            c.reset()

    def act(self, obs, episode_start):
        return self.active.act(obs, episode_start)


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
