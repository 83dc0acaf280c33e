"""What the Fourier x Chebyshev plants share (docs/architecture.md, docs/adding-a-plant.md).

A plant (:class:`~flowenvs.physics.rbc.RBCPlant`, :class:`~flowenvs.physics.channel.ChannelPlant`)
holds a batch of independent flows.  Its state is a short list of nodal arrays of shape
``(batch, modes, n)`` (Fourier modes flattened, ``n`` Chebyshev nodes across the layer):
the wall-normal velocity (with the mean flow in mode 0) and, in 3D, the wall-normal
vorticity (with the second mean-flow component in mode 0).  :class:`SpectralPlant` keeps
what does not depend on the physics: the parameter and batch checks, the Fourier grid of
a 2D or 3D box, reshaping between flat and spectral mode layouts, the state as named
arrays (``get_state`` / ``set_state`` for checkpoints, ``set_member`` for one member),
finiteness, and the local Chebyshev spacing of the CFL number.  The one kinematic
identity both plants need, the horizontal velocity from the wall-normal velocity and
vorticity, is :func:`horizontal_velocity`.
"""

from __future__ import annotations

import numpy as np

from ..core import FourierGrid

__all__ = ["SpectralPlant", "horizontal_velocity", "resolve_params"]


def resolve_params(params, kw: dict, cls):
    """``params`` (an instance of ``cls`` or None) updated by the keyword fields ``kw``."""
    if params is None:
        return cls(**kw)
    if not isinstance(params, cls):
        raise TypeError(f"params must be a {cls.__name__}, got {type(params).__name__}")
    return params.replace(**kw) if kw else params


def horizontal_velocity(i_a1, i_a2, inv_k2, d_normal, omega_normal, out=None, work=None):
    """Horizontal velocity ``(u1, u2)`` of a Fourier mode from the wall-normal velocity.

    With ``(e1, e2, n)`` a right-handed frame (``n`` the wall normal), horizontal
    wavenumbers ``(a1, a2)`` (``i_a1 = i a1``, ``i_a2 = i a2``), ``d_normal`` the normal
    derivative of the wall-normal velocity (or of any of its normal derivatives, with
    ``omega_normal`` differentiated alike) and ``omega_normal = du2/dx1 - du1/dx2``:
    continuity ``i a1 u1 + i a2 u2 + d_normal = 0`` and the definition of the vorticity give

        u1 = (i a1 d_normal + i a2 omega_normal) / k^2,
        u2 = (i a2 d_normal - i a1 omega_normal) / k^2.

    ``inv_k2`` is ``1 / k^2`` (0 for the mean mode, which the caller sets itself).
    Convection: ``(e1, e2, n) = (x, y, z)``; channel: ``(z, x, y)``.  ``out``: a pair of
    complex arrays to write ``(u1, u2)`` into, with ``work`` one more of the same shape (the
    same operations in the same order, so the same values bit for bit, without temporaries).
    """
    if out is None:
        u1 = inv_k2 * (i_a1 * d_normal + i_a2 * omega_normal)
        u2 = inv_k2 * (i_a2 * d_normal - i_a1 * omega_normal)
        return u1, u2
    u1, u2 = out
    for u, a, b, op in ((u1, i_a1, i_a2, np.add), (u2, i_a2, i_a1, np.subtract)):
        np.multiply(a, d_normal, out=u)
        op(u, np.multiply(b, omega_normal, out=work), out=u)
        np.multiply(inv_k2, u, out=u)
    return u1, u2


class SpectralPlant:
    """Base of the batched Fourier x Chebyshev plants.

    A subclass sets :attr:`STATE` (the names of its state arrays: the first always
    present, the second in 3D only) and :attr:`INPUTS` (the names of its held wall
    inputs with their trailing shapes), calls :meth:`_init_common` first in its
    ``__init__``, builds ``self.stepper`` and its grids, and calls ``reset()``.
    """

    STATE: tuple = ()
    """Names of the state arrays, ``(2D and 3D, 3D only)``."""
    INPUTS: dict = {}
    """Held wall inputs: name -> shape after the batch axis, as a function of the plant."""

    # ------------------------------------------------------------------ construction
    def _init_common(self, params, param_cls, batch, linear, kw):
        params = resolve_params(params, kw, param_cls)
        if int(batch) != batch or batch < 1:
            raise ValueError(f"batch must be a positive integer, got {batch!r}")
        if not isinstance(linear, (bool, np.bool_)):
            raise ValueError(f"linear must be a bool, got {linear!r}")
        self.params = params
        self.batch = int(batch)
        self.linear = bool(linear)
        return params

    @staticmethod
    def _box(p, nx, Lx, n_span, L_span, dealias):
        """The Fourier grid of the box: ``(nx,)`` in 2D, ``(n_span, nx)`` in 3D (the
        grid's first direction is the second horizontal direction of the flow)."""
        if n_span is None:
            return FourierGrid((nx,), (Lx,), dealias=dealias)
        return FourierGrid((n_span, nx), (L_span, Lx), dealias=dealias)

    @property
    def is_3d(self) -> bool:
        return self.params.ndim == 3

    # ------------------------------------------------------------------ state
    def _state_shapes(self):
        """Shapes of the two state arrays (the second used in 3D only)."""
        shape = (self.batch, self.n_modes, self.cheb.n)
        return shape, shape

    def states(self) -> list:
        """The state arrays in :attr:`STATE` order (the 3D-only one left out in 2D)."""
        names = self.STATE if self.is_3d else self.STATE[:1]
        return [getattr(self, k) for k in names]

    def _set_states(self, arrays) -> None:
        names = self.STATE if self.is_3d else self.STATE[:1]
        for k, a in zip(names, arrays):
            setattr(self, k, a)

    def _reset_state(self, main=None, second=None) -> None:
        """Zero (or the given) state, zero held inputs, ``t = 0``, no history."""
        s1, s2 = self._state_shapes()
        first, other = self.STATE
        setattr(self, first, np.zeros(s1, dtype=complex) if main is None else self._check(main, s1))
        if self.is_3d:
            setattr(self, other, np.zeros(s2, dtype=complex) if second is None else self._check(second, s2))
        else:
            if second is not None:
                raise ValueError(f"a 2D plant has no eta (wall-normal vorticity) state {other!r}")
            setattr(self, other, None)
        self.t = np.zeros(self.batch)
        for name, shape_fn in self.INPUTS.items():
            setattr(self, name, np.zeros((self.batch,) + shape_fn(self), dtype=complex))
        self.stepper.reset_history()

    def set_member(self, b, main, second=None):
        """Replace the state of batch member(s) ``b``; their time, held wall inputs and
        multistep history restart (the second array, 3D only, defaults to zero)."""
        first, other = self.STATE
        getattr(self, first)[b] = main
        if self.is_3d:
            getattr(self, other)[b] = 0.0 if second is None else second
        self.t[b] = 0.0
        for name in self.INPUTS:
            getattr(self, name)[b] = 0.0
        self.stepper.reset_history(b)

    def get_state(self) -> dict:
        """Everything the next steps depend on, as arrays: the state, ``t``, the held wall
        inputs and the stepper's multistep history (keys ``stepper/...``).  :meth:`set_state`
        on a plant with the same parameters and batch continues bit for bit
        (:mod:`flowenvs.physics.state_io` writes it to disk)."""
        names = self.STATE if self.is_3d else self.STATE[:1]
        out = {k: getattr(self, k).copy() for k in names}
        out["t"] = self.t.copy()
        out.update({k: getattr(self, k).copy() for k in self.INPUTS})
        out.update({"stepper/" + k: v for k, v in self.stepper.history_state().items()})
        return out

    def set_state(self, state: dict) -> None:
        """Restore a :meth:`get_state` dict (shapes are checked)."""
        s1, s2 = self._state_shapes()
        first, other = self.STATE
        setattr(self, first, self._check(state[first], s1))
        if self.is_3d:
            if other not in state:
                raise ValueError(f"a 3D plant state needs {other!r} (eta, the wall-normal vorticity)")
            setattr(self, other, self._check(state[other], s2))
        elif other in state:
            raise ValueError(f"a 2D plant has no eta (wall-normal vorticity) state {other!r}")
        t = np.array(state["t"], dtype=float)
        if t.shape != (self.batch,):
            raise ValueError(f"t must have shape {(self.batch,)}, got {t.shape}")
        self.t = t
        for name, shape_fn in self.INPUTS.items():
            setattr(self, name, self._check(state[name], (self.batch,) + shape_fn(self)))
        self.stepper.set_history_state({k[8:]: v for k, v in state.items() if k.startswith("stepper/")})

    def _advance(self, bc_main, nsteps, project) -> None:
        """``nsteps`` solver steps with the boundary values ``bc_main`` of the first system
        held (the second, 3D only, has homogeneous constraints); ``project(states)`` applies
        the plant's constraint after every step (Hermitian symmetry, zero flux, ...) and
        returns the states kept."""
        bc = [bc_main] + ([None] if self.is_3d else [])
        names = self.STATE if self.is_3d else self.STATE[:1]
        step, dt = self.stepper.step, self.params.dt
        for _ in range(int(nsteps)):
            for k, a in zip(names, project(step([getattr(self, k) for k in names], 0.0, bc))):
                setattr(self, k, a)
            self.t = self.t + dt

    def _check(self, a, shape):
        a = np.array(a, dtype=complex)
        if a.shape != shape:
            raise ValueError(f"state must have shape {shape}, got {a.shape}")
        return a

    # ------------------------------------------------------------------ layouts
    def spectral(self, a):
        """Reshape a flat-mode array ``(B, modes, ...)`` to ``(B, *mode_shape, ...)``."""
        return a.reshape(a.shape[:1] + self.mode_shape + a.shape[2:])

    def flat(self, a):
        """Inverse of :meth:`spectral`."""
        return a.reshape(a.shape[:1] + (self.n_modes,) + a.shape[1 + len(self.mode_shape):])

    def _unflat(self, a, axis):
        """Unflatten the mode axis ``axis`` of ``a`` to ``mode_shape``."""
        return a.reshape(a.shape[:axis] + self.mode_shape + a.shape[axis + 1:])

    # ------------------------------------------------------------------ health
    def is_finite(self) -> np.ndarray:
        """Whether every state value of each member is finite, ``(B,)``."""
        ok = np.ones(self.batch, dtype=bool)
        for a in self.states():
            ok &= np.isfinite(a).all(axis=(1, 2))
        return ok

    def _local_spacing(self) -> np.ndarray:
        """The smaller Chebyshev spacing next to each node (the CFL length across the layer)."""
        out = self.__dict__.get("_dz_local")
        if out is None:
            d = np.diff(self.cheb.z)
            out = self._dz_local = np.minimum(np.r_[d[0], d], np.r_[d, d[-1]])
        return out
