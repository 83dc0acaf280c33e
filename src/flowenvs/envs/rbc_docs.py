"""Docstrings of the convection envs: the shared template and its per-env fillings.

:data:`DOC_COMMON` is the user documentation common to ``RBCSuppress-v0`` and
``RBCSuppress3D-v0`` (Description, Action Space, Observation Space, Rewards, Starting
State, Episode End, Arguments, Version History); :data:`SUPPRESS_DOC` and
:data:`SUPPRESS_3D_DOC` are it filled in for each, set as the env classes' ``__doc__`` in
:mod:`flowenvs.envs.rbc`.  Measured results and speed figures are in docs/envs.md.
"""

from __future__ import annotations

from .base import wrap_doc
from .rbc_config import ROLL_PAIRS

__all__ = ["DOC_COMMON", "SUPPRESS_DOC", "SUPPRESS_3D_DOC"]

DOC_COMMON = """
    ## Description

    A layer of fluid between no-slip walls at z = 0 and z = 1, periodic in x{y_text}, heated from
    below at Rayleigh number ``Ra`` (layer depth d; Ra_c = 1707.762) and Prandtl number ``Pr``.
    Pseudo-spectral DNS (Fourier{fourier_text} x Chebyshev, {scheme} IMEX) of the Boussinesq
    equations in units of d, d^2/kappa and Delta T (docs/units.md).  The actuator sets the
    lower-wall temperature perturbation ``theta_c`` (the upper wall stays at theta = 0);
    sensors read theta on horizontal planes.  Without control the layer convects in
    steady rolls (Nu = 2.60 at the 2D defaults); the task is to bring it back to the
    conduction state, Nu = 1 (Or & Speyer).  How the reference controllers and trained
    agents do, and what a step costs: docs/envs.md.

    {grid}

    ## Action Space

    ``Box(-1, 1, shape={act_shape}, float32)``: theta_c / theta_max at ``n_act`` evenly spaced
    points per direction{act_axes} of the lower wall, ``x_j = j Lx / n_act``.  The wall
    temperature applied is the band-limited (trigonometric) interpolant of these point values
    on the DNS grid (modes up to the smaller of the two Nyquist limits, the actuator's own
    Nyquist mode dropped), held constant over the env step (zero-order hold).  Entries outside
    [-1, 1] are clipped, and ``info["clipped"]`` counts them; NaN or infinite entries, and a
    wrong shape, raise ``ValueError``.

    Double-plane actuation (``actuation="both"``; docs/robustness-env.md): the action gains a
    leading axis of 2, shape ``(2,) + {act_shape}``, row 0 the lower wall and row 1 the upper
    wall (a positive value heats that wall, as at the lower wall); each row is clipped,
    scaled and (with ``zero_mean_action``) has its mean removed like the single-plane action,
    and the control penalty and ``info["control_norm"]`` take the rms of both applied
    patterns together, ``sqrt(<theta_lo^2> + <theta_up^2>)``.

    The horizontal mean of theta_c: by default (``zero_mean_action=True``) the mean of the
    clipped, scaled point values is subtracted, so only the fluctuating part acts (point
    values then lie in [-2 theta_max, 2 theta_max]), as in the seed's suppression problem.
    With ``zero_mean_action=False`` the mean is applied too: it changes the temperature
    difference across the layer, hence the mean temperature profile and Nu at both walls.
    A uniform theta_c = c gives the conduction profile theta = c (1 - z) and Nu = 1 + c, and
    acts like an effective Rayleigh number Ra (1 + c): uniform cooling by
    c < -(1 - Ra_c / Ra) (c < -0.83 at Ra = 1e4) stops convection outright and gives Nu < 1,
    a positive reward that agents will find; that is why the mean is removed by default.

    ## Observation Space

    ``Box(-b, b, shape={obs_shape}, float32)`` (float64 with ``observation_dtype="float64"``):
    theta (the perturbation of the conduction
    profile T = 1 - z, in units of Delta T) on the sensor planes ``z = sensor_heights``
    (default 0.2, 0.5, 0.8), at ``n_obs`` evenly spaced points per direction{obs_axes}.  The
    values are those of the field's Fourier series truncated to the sensor grid's Nyquist
    limit (an anti-aliased reading, not raw point samples when ``n_obs < nx``).
    ``T = 1 - z + theta`` obeys a maximum principle between the wall values 1 + theta_c and 0,
    so ``|theta| <= 1 + theta_max`` (``1 + 2 theta_max`` with ``zero_mean_action``); the box
    bound is twice that, ``b = 2 (1 + theta_max)`` (5 at the defaults), and a reading outside
    it counts as divergence, so every observation returned lies in the box.

    ## Rewards

    ``r = -(Nu - 1) - control_penalty * <theta_c^2>`` after each env step, with
    ``Nu = (Nu_lower + Nu_upper) / 2``, ``Nu_wall = 1 - d<theta>/dz`` at each wall (horizontal
    mean) and ``<theta_c^2>`` the wall mean square of the applied temperature
    (``info["control_norm"]**2``).  r = 0 at conduction with no control; about -1.6 for the
    uncontrolled rolls.  A diverging step (see Episode End) instead returns
    ``-max(1, Nu_0 - 1) * (steps left in the episode, this one included)``, Nu_0 the Nusselt
    number of the initial rolls: ending the episode by blowing up is never cheaper than
    leaving the rolls alone.

    With ``reward="quadratic"`` the reward is the (negated) LQR stage cost, scaled by the
    initial theta energy: ``r = -(<theta^2>_V + control_penalty * <theta_c^2>) / E_0``, with
    ``<theta^2>_V`` the volume mean of theta^2 (``info["theta_rms"]**2``) and ``E_0`` the
    ``<theta^2>_V`` of the initial state without the noise: ``init_amplitude**2`` for
    ``initial_state="modes"``, that of the rolls for ``"rolls"`` (``init_amplitude**2`` if
    there are none), so r is about -1 at the start with no control.  A diverging step then
    returns ``-max(1, max_theta_rms**2 / E_0)`` per step left (the cost of sitting on the
    divergence bound for the rest of the episode).  ``reward="nusselt"`` is rejected with
    ``linear=True``: the linear plant keeps the mean profile, so Nu = 1 throughout.

    With ``reward="log_quadratic"`` the reward is the logarithm of that cost's square root:
    ``r = -ln(sqrt((<theta^2>_V + control_penalty * <theta_c^2>) / E_0))``, so it reads the
    perturbation's growth on every scale alike: a state growing at rate sigma with no control
    earns ``r = -sigma t`` at time t, from rms 1e-4 as from 1e-2 (where the Nusselt reward
    of a slowly growing law is too small to see, and the quadratic one spans many orders of
    magnitude).  A diverging step returns ``-max(1, ln(max_theta_rms / sqrt(E_0)))`` per
    step left.

    ## Starting State

    Steady finite-amplitude 2D rolls, {rolls} roll pairs per box (wavenumber 3 alpha_x, roll
    axes{roll_axes}), converged on the plant's own x-modes (so they are a fixed point of the
    DNS to round-off; cached per parameters), shifted by a distance drawn from the seed
    (``random_phase=True``, the default: uniform over the box in every horizontal direction,
    and in a square 3D box turned to vary in y with probability 1/2), so that seeds give
    different starts and a policy must be a feedback law, not a replayed sequence; plus
    Gaussian noise of standard deviation
    ``noise`` on theta at every interior grid node, projected onto the resolved modes (the
    boundary rows and the Hermitian symmetry hold exactly).  If the conduction state is
    linearly stable at that wavenumber (Ra below onset) the start is conduction plus noise.

    With ``initial_state="developed"`` (the default above Ra = 3e4, where the steady rolls
    are no longer the state the layer settles in from a generic start): a developed
    convecting state, from a seeded spin-up of the env's own plant (conduction plus noise
    of std 1e-3, no control, ``spinup_time``, default 150 free-fall times), shifted by the
    seed's random distance as the rolls are, plus the ``noise``.  The spin-up is built once
    (tqdm bar) and kept in the user's cache directory (:mod:`flowenvs.cache`), keyed by
    every parameter that changes it; :func:`prepare` builds it ahead (``flowenvs
    prepare``).  ``initial_nusselt`` is then the time mean of Nu over its last third.

    With ``initial_state="modes"`` (the default with ``linear=True``): a random small
    perturbation of the conduction state made of the growing eigenmodes of the plant's own
    linearised operator (every resolved wavenumber k > 0 and every eigenvalue with positive
    real part; the least-stable mode of each wavenumber if none grows), each with an
    independent complex standard normal coefficient (random amplitude and phase), scaled to
    a volume rms of theta of ``init_amplitude`` (default 1e-2), plus the ``noise`` as above.
    ``linear=True`` with ``"rolls"`` is rejected (the rolls are no fixed point of the
    linear plant).

    ## Episode End

    - Truncation: after ``round(episode_time / (control_interval * dt))`` env steps (300 at
      the defaults, 0.6 diffusion times).
    - Termination (divergence): the state is not finite, or the advective CFL number
      ``info["cfl"]`` (local Chebyshev spacing) exceeds 1 (nonlinear plant only: the linear
      one has no advection), or the volume rms of theta exceeds
      ``max_theta_rms`` (default 10; the rolls have about 0.21), or a sensor reading leaves
      the observation box.  Then ``terminated=True``,
      ``info["diverged"]=True``, ``info["diverged_reason"]`` names the tests that fired
      (``""`` otherwise) and the observation returned is the last finite one.

    Stepping a single env after its episode ended (or before reset) raises
    ``gymnasium.error.ResetNeeded``; the vector env autoresets (next step).

    ``info``: ``nu_lower``, ``nu_upper``, ``kinetic_energy`` (volume mean of |u|^2/2, in
    (kappa/d)^2), ``control_norm`` (rms of theta_c over the wall), ``time`` (diffusion times
    since reset), ``clipped``, ``cfl``, ``theta_rms``, ``diverged``, ``diverged_reason`` and ``Ra`` (the plant's
    Rayleigh number now; it changes only with ``ra_schedule``).

    ## Arguments

    - ``Ra`` (1e4): Rayleigh number, based on the layer depth.
    - ``Pr`` (7): Prandtl number.
    - ``alpha_x`` (1): fundamental wavenumber in x, ``Lx = 2 pi / alpha_x`` (units of d).{extra_args}
    - ``nx`` ({nx}){ny_text}: Fourier grid points (even, >= 4); ``nz`` ({nz}): Chebyshev nodes (>= 9).
    - ``dt`` (4e-4): solver time step (diffusion times); ``scheme`` ("sbdf2", or "cnab2",
      "ars443").
    - ``control_interval`` (5): solver steps per env step (the action is held over them).
    - ``episode_time`` (0.6): episode length in diffusion times.
    - The defaults of ``nx``{ny_text}, ``nz``, ``dt``, ``control_interval`` and
      ``episode_time`` (``None``) follow from ``Ra`` (and ``Pr``) by the preset table of
      docs/convection-presets.md (:data:`~flowenvs.physics.rbc.PRESETS_2D` /
      ``PRESETS_3D``); the values above are those of Ra <= 1.5e4.  Ra is limited to 1e6
      (2D) and 1e5 (3D) (``ValueError`` beyond).  A grid set by hand that fails a
      resolution measure for its Ra (:func:`~flowenvs.physics.rbc.resolution_check`: nodes
      in the thermal boundary layer, horizontal points per boundary-layer thickness) gets
      a :class:`ResolutionWarning` naming the measure.
    - ``spinup_time`` (None: 150 free-fall times ``1 / sqrt(Ra Pr)``), ``spinup_seed`` (0):
      the spin-up of the developed start (``initial_state="developed"``).
    - ``theta_max`` (1.5): theta_c for an action of +-1 (units of Delta T).
    - ``n_act`` ({n_def}), ``n_obs`` ({n_def}): actuator and sensor points per direction (even, >= 4).
    - ``sensor_heights`` ((0.2, 0.5, 0.8)): sensor planes, each in (0, 1).  At high Ra the
      planes set how robust an LQG is to a plant off its design Ra: at 1.6e5 the loop on
      the default planes tolerates 0.2%, on five (0.1, 0.3, ..., 0.9) 6-14%
      (docs/onset-map.md, "What stops the ramp").
    - ``control_penalty`` (1e-2): lambda in the reward.
    - ``noise`` (1e-6): std of the initial theta noise at each interior node.
    - ``zero_mean_action`` (True): remove the horizontal mean of theta_c.
    - ``max_theta_rms`` (10): divergence bound on the volume rms of theta.
    - ``linear`` (False): drop the nonlinear terms (``RBCPlant(..., linear=True)``: the
      DNS's own linear step, the exact discrete-time linear twin; see ``RBCLinear-v0``).
    - ``reward`` ("nusselt"): "nusselt", "quadratic" or "log_quadratic" (see Rewards).
    - ``initial_state`` (None): "rolls", "modes" or "developed" (see Starting State); None
      picks "rolls" for the nonlinear plant up to Ra = 3e4 (:data:`RA_ROLLS_MAX`),
      "developed" above, and "modes" for the linear one.
    - ``init_amplitude`` (1e-2): volume rms of theta of the "modes" start.
    - ``random_phase`` (True): draw the roll phase (and the 3D roll orientation) from the
      seed; False starts every seed from the same rolls (only the noise differs).
    - ``ra_schedule`` (()): step changes of the Rayleigh number during an episode,
      ``((t_1, Ra_1), (t_2, Ra_2), ...)`` (increasing times > 0, diffusion times since
      reset).  At the end of the first env step whose time reaches ``t_i`` the plant's Ra
      becomes ``Ra_i`` (``RBCPlant.set_rayleigh``: a step of the wall temperature
      difference, with the transient conductive temperature it brings), before the
      observation is read; ``info["Ra"]`` announces the value now.  Each reset returns to
      ``Ra``.  Single envs only (a vector env rejects it: its members share one Ra).
    - Robustness options (all off by default; docs/robustness-env.md).  The public
      ``params`` / ``config`` (what model-based controllers design on) keep the nominal
      values; only the plant and its sensors see the mismatch.
    - ``actuator_lag`` (0): time constant tau_d (diffusion times) of a first-order lag
      ``d theta_w/dt = (theta_cmd - theta_w) / tau_d`` between the action (theta_cmd, held
      over the env step) and the wall temperature theta_w, discretised exactly per solver
      step, ``theta_w <- a theta_w + (1 - a) theta_cmd`` with ``a = exp(-dt / tau_d)``; the
      lag state is the plant's wall value, reset with the episode.  ``info["control_norm"]``
      is then the rms of the applied theta_w and ``info["command_norm"]`` that of theta_cmd.
    - ``sensor_noise`` (0): std (Delta T) of Gaussian noise added to every reading, drawn
      from the episode's seed (a function of the seed and the step), clipped to the box.
    - ``observation_dtype`` ("float32"): the readings' precision, "float32" (what RL libraries
      expect) or "float64" (the plant's).  float32 rounds each reading to about 7 digits:
      where the readings carry a large horizontally uniform part, as after an
      ``ra_schedule`` step (the conduction transient, some 1e-2 of Delta T), the rounding
      (some 1e-9) is sensor noise at every wavenumber to a feedback loop that holds
      perturbations far below it; linear controllers near conduction at high Ra want float64.
      (The multi-agent views, ``flowenvs.envs.multiagent`` and the PettingZoo env, stay
      float32.)
    - ``sensor_height_error`` (0): offsets of the sensor planes from ``sensor_heights``:
      a std (offsets drawn per episode from the seed, Gaussian) or one fixed offset per
      plane.  The realised heights are ``info["sensor_heights"]``.
    - ``randomize`` ({{}}): ``{{name: (lo, hi)}}`` for ``Ra``, ``Pr``, ``actuator_lag``:
      drawn uniformly per episode from the seed (``lo == hi``: a fixed off-design plant).
      An interval of Ra or Pr rebuilds the plant at each reset (single envs only; the
      start is then the rolls of the realised Ra and Pr, converged for each new value).
      The preset step (``dt`` left ``None``) is that of the largest Pr of the interval.
    - ``plant_kwargs`` ({{}}): extra :class:`~flowenvs.physics.rbc.RBCParams` fields passed
      to the plant and to ``params``: the finite walls ``wall_lower`` / ``wall_upper``,
      ``(thickness, k_wall / k_fluid)`` (quasi-steady) or ``(thickness, k_wall / k_fluid,
      kappa_wall / kappa_fluid)`` (a dynamic wall with its own heat equation; the plant's
      state then carries the wall nodes), the actuator heating the lower wall's outer
      surface.
    - ``actuation`` ("lower"): the actuated walls, ``"lower"`` or ``"both"`` (double-plane
      actuation: the action ``(2, ...)``, above; the lag acts on both walls alike).
      With any robustness option on, ``info`` also holds the realised ``Pr``,
      ``actuator_lag``, ``sensor_noise`` and ``sensor_heights``.
    - ``render_mode`` (None or "rgb_array"): frames of the total temperature T = 1 - z + theta
      (colour range [0, 1]) drawn with matplotlib's Agg canvas.

    Unknown keyword arguments raise ``TypeError``; invalid values raise ``ValueError``.
    ``reset`` takes no options.

    ## Version History

    - v0: initial version; the roll phase drawn from the seed (``random_phase``) since
      flowenvs 0.2 (before, every seed started from the same rolls).  The robustness
      options (``actuator_lag``, ``sensor_noise``, ``sensor_height_error``, ``randomize``,
      ``plant_kwargs``) were added later, off by default: the default env is unchanged.
      Later still: Ra-dependent presets (grid, step, control interval, episode length), the
      Ra limits, the ``"developed"`` start (``spinup_time``, ``spinup_seed``), and the roll
      start of finite walls computed with those walls (before: the isothermal rolls);
      dynamic finite walls and double-plane actuation (``actuation``), and the
      ``"log_quadratic"`` reward.  At the default Ra (1e4) every number is unchanged.
"""


SUPPRESS_DOC = (
    "Suppress 2D Rayleigh-Benard convection rolls with a lower-wall heater (``RBCSuppress-v0``).\n"
    + DOC_COMMON.format(
        y_text="", fourier_text="", scheme="SBDF2 by default",
        grid=wrap_doc(
            "The defaults follow the preset row of Ra <= 1.5e4 (docs/convection-presets.md): "
            "nx = 64, nz = 33, dt = 4e-4, 5 solver steps per env step, 300-step episodes of "
            "0.6 diffusion times."
        ),
        act_shape="(n_act,)", act_axes="", obs_shape="(planes, n_obs)", obs_axes="",
        rolls=ROLL_PAIRS, roll_axes=" along z-y", extra_args="", nx=64, ny_text="", nz=33, n_def=32,
    )
)

SUPPRESS_3D_DOC = (
    "Suppress 3D Rayleigh-Benard convection with a lower-wall heater (``RBCSuppress3D-v0``).\n"
    + DOC_COMMON.format(
        y_text=" and y", fourier_text=" x Fourier", scheme="SBDF2 by default",
        grid=wrap_doc(
            "The default grid is one a CPU can step, nx = ny = 16, nz = 25 (Lx = Ly = 2 pi; the "
            "seed's report used 32 x 32 Fourier modes).  At this resolution the initial rolls "
            "hold only the x-modes 0, 3 and 6 and have Nu = 2.39 (2.60 when converged in nx, "
            "e.g. nx = ny = 32): a coarse but self-consistent plant."
        ),
        act_shape="(n_act, n_act)", act_axes=" (array axes [y, x])",
        obs_shape="(planes, n_obs, n_obs)", obs_axes=" (array axes [plane, y, x])",
        rolls=ROLL_PAIRS, roll_axes=" parallel to y",
        extra_args="\n    - ``alpha_y`` (1): fundamental wavenumber in y, ``Ly = 2 pi / alpha_y``.",
        nx=16, ny_text=", ``ny`` (= nx)", nz=25, n_def="min(32, nx, ny)",
    )
)
