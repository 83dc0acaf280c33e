"""Docstrings of the channel envs: the shared template and its per-env fillings.

:data:`DOC_COMMON` is the user documentation common to ``ChannelDrag-v0`` and
``ChannelDrag3D-v0`` (Description, Action Space, Observation Space, Rewards, Starting State,
Episode End, Arguments, Version History); :data:`DRAG_DOC` and :data:`DRAG_3D_DOC` are it
filled in for each, set as the env classes' ``__doc__`` in :mod:`flowenvs.envs.channel`.
Measured results, stability runs and speed figures are in docs/envs.md.
"""

from __future__ import annotations

from .base import wrap_doc

__all__ = ["DOC_COMMON", "DRAG_DOC", "DRAG_3D_DOC"]

DOC_COMMON = """
    ## Description

    Plane channel flow between no-slip walls at y = -1 and y = +1, periodic in x{z_text},
    driven at constant flux ``Q = int U dy = 4/3`` (laminar ``U = 1 - y^2``), at Reynolds
    number ``Re = U_c h / nu`` (2000).  Pseudo-spectral DNS (Fourier{fourier_text} x
    Chebyshev, SBDF2 IMEX by default) in units of h, U_c and h / U_c (docs/units.md).  The
    actuator is wall-normal blowing/suction with zero net mass flux on each wall; sensors
    read the wall shear.  The drag is ``D = (dU/dy|_-1 - dU/dy|_+1) / 2`` (laminar 2).  The
    task (Min, Kang, Speyer & Kim): the least total power, pumping plus actuation, at this
    flux.  Upstream travelling waves (``flowenvs.controllers.travelling_wave``) lower D
    below the laminar value, but at an actuation cost above the saving (Bewley's bound: no
    zero-net-flux control beats laminar flow in net power), so from the laminar start the
    best return is about 0.  How the reference controllers and trained agents do, and what a
    step costs: docs/envs.md.

    {grid}

    ## Action Space

    ``Box(-1, 1, shape={act_shape}, float32)``: the wall-normal velocity ``v_w / a_max`` at
    ``n_act`` evenly spaced points per direction{act_axes}, ``x_j = j Lx / n_act``, on the
    lower (y = -1) and upper (y = +1) wall (``walls="both"``: axis 0 is [lower, upper]) or
    on one wall (``walls="lower"`` / ``"upper"``: no wall axis, the other wall is held at
    v = 0).  ``v > 0`` is along +y at both walls (blowing at the lower wall, suction at the
    upper).  The wall velocity applied is the band-limited (trigonometric) interpolant of
    ``a_max`` times the clipped point values, on the DNS modes up to the smaller of the two
    Nyquist limits (the actuator's own Nyquist mode dropped), with its mean removed on each
    wall (zero net mass flux: point values then lie in [-2 a_max, 2 a_max]), held constant
    over the env step (zero-order hold).  Entries outside [-1, 1] are clipped and
    ``info["clipped"]`` counts them; NaN or infinite entries, and a wrong shape, raise
    ``ValueError``.

    ## Observation Space

    ``Box(-obs_bound, obs_bound, shape={obs_shape}, float32)``: the streamwise wall shear
    du/dy (total velocity, so laminar +2 at y = -1 and -2 at y = +1) at ``n_obs`` evenly
    spaced points per direction{obs_axes} of the lower and upper wall (rows 0, 1); with
    ``observe_pressure=True`` also the wall pressure (rows 2, 3; rho U_c^2, mean removed).
    The values are those of the field's Fourier series truncated to the sensor grid's
    Nyquist limit (an anti-aliased reading); the mean of rows 0 and 1 gives D exactly:
    ``D = (mean(obs[0]) - mean(obs[1])) / 2``.  A reading outside the box (``obs_bound`` =
    1e4, well above the readings of bang-bang actions at a_max = 0.25) counts as divergence,
    so every observation returned lies in it.

    ## Rewards

    The net power saving relative to the reference (laminar) flow at the same flux,
    averaged over the env step, in units of the reference pumping power:

        r = (P_ref - P_pump - P_input) / P_ref,   P_ref = (4/3) D_ref / Re,
        P_pump = (4/3) <D> / Re,

    with ``D_ref = reference_drag`` (2, laminar; ``P_ref = 8 / (3 Re)``), ``<D>`` the step's
    time average of the drag (trapezoid rule over the solver steps) and ``P_input`` the
    step's mean power put into the flow by the actuator, per unit plan area (both walls),
    from the energy balance ``dE/dt = P_pump + P_input - dissipation``:
    ``P_input = Delta E / (control_interval dt) + <dissipation> - P_pump``.  The energy
    balance counts the work of the impulsive pressure at every change of the held wall
    velocity, which the instantaneous ``<p_w v_w>`` at the sampling instants misses (and
    an agent could exploit).  The time averages matter: every change of the held wall
    velocity starts a thin near-wall transient, so D swings within a hold (``<D>``, not the
    end-of-hold D, is what the DNS of the continuous actuation gives; docs/envs.md).  The
    observation is sampled at the end of the hold, so it carries that transient too.
    ``r = 0`` for laminar flow without control.  Switching an actuation on from rest costs a
    one-off large negative reward in its first step: the work of the impulsive start (the
    potential-flow energy of the start, independent of dt and ny).  The return divided by the
    number of steps is the episode's mean net saving.
    A diverging step (see Episode End) instead returns ``-divergence_penalty * (steps left in
    the episode, this one included)``.

    ## Starting State

    Laminar Poiseuille flow (``initial_state="laminar"``, the default; D = 2 exactly, and it
    stays there without control), or laminar flow plus a random smooth, divergence-free
    perturbation with rms wall-normal velocity ``init_amplitude`` drawn from the env's seeded
    generator (``initial_state="perturbed"``; ``ChannelPlant.random_perturbation``).  {turb}

    ## Episode End

    - Truncation: after ``round(episode_time / (control_interval * dt))`` env steps
      ({n_steps} at the defaults, {episode_time} h / U_c).
    - Termination (divergence): the state is not finite, or the advective CFL number
      ``info["cfl"]`` exceeds ``max_cfl`` (3), or a sensor reading leaves the observation box.
      Then ``terminated=True``, ``info["diverged"]=True``, ``info["diverged_reason"]`` names
      the tests that fired (``""`` otherwise) and the observation returned is the last finite
      one.  ``info["cfl"]`` is conservative: it divides the wall-normal velocity
      by the local Chebyshev spacing, so the wall transpiration counts against the smallest
      spacing.  What ran stable at the defaults: docs/envs.md.{cfl_note}

    Stepping a single env after its episode ended (or before reset) raises
    ``gymnasium.error.ResetNeeded``; the vector env autoresets (next step).

    ``info``: ``drag`` (``<D>``, the time average of D over the env step), ``delta_drag``
    (``<D> - 2``), ``drag_end`` (D at the end of the step), ``p_input`` (the step's mean
    actuation power, rho U_c^3 per unit plan area), ``p_pump`` (the step's mean pumping
    power ``(4/3) <D> / Re``), ``efficiency`` (``(P_ref - P_pump) / P_input``, the
    pumping power saved per unit actuation power, eq. 4.1 of the seed's Appendix D; NaN
    without actuation), ``net_saving`` (the reward before any divergence penalty), ``time``
    (h / U_c since reset), ``clipped``, ``cfl``, ``diverged`` and ``diverged_reason``.

    ## Arguments

    - ``Re`` (2000): Reynolds number ``U_c h / nu``.
    - ``alpha`` (0.5): fundamental streamwise wavenumber, ``Lx = 2 pi / alpha`` (4 pi).{extra_args}
    - ``nx`` ({nx}){nz_text}: Fourier points (even, >= 4); ``ny`` ({ny}): Chebyshev nodes (>= 13).
    - ``dt`` ({dt}): solver time step (h / U_c); ``scheme`` ("sbdf2", or "cnab2", "ars443";
      ars443 loses accuracy where the held wall velocity changes: docs/envs.md).
    - ``control_interval`` ({ci}): solver steps per env step (the action is held over them).
    - ``episode_time`` (100): episode length in h / U_c.  Travelling waves from laminar reach a
      steady drag only after several hundred h / U_c (the mean flow diffuses on the time
      scale Re / (pi/2)^2); 100 holds most of the transient.
    - ``a_max`` (0.25): wall velocity of an action of +-1 (U_c).
    - ``walls`` ("both"): actuated walls, "both", "lower" or "upper".
    - ``n_act`` ({n_def}), ``n_obs`` ({n_def}): actuator and sensor points per direction (even, >= 4).
    - ``observe_pressure`` (False): add the wall pressure to the observation.  The wall
      pressure comes from d^2u/dy^2 at the wall and needs the near-wall layer resolved
      (ny = 65 for a travelling wave with a <= 0.1, ny = 97 for a = 0.25; docs/envs.md); the
      reward does not use it.
    - ``initial_state`` ("laminar" or "perturbed"), ``init_amplitude`` (0.01): see Starting State.
    - ``reference_drag`` (2): D_ref of the reward (a turbulent mean drag for a turbulent start).
    - ``max_cfl`` (3), ``obs_bound`` (1e4): divergence bounds.
    - ``divergence_penalty`` (10): reward per step left charged at divergence.
    - ``linear`` (False): drop the nonlinear terms (``ChannelPlant(..., linear=True)``, the
      DNS's own linear step; see ``ChannelLinear-v0``); needs ``reward="quadratic"`` and
      ``initial_state="perturbed"``.
    - ``reward`` ("power"): "power" (see Rewards) or "quadratic":
      ``r = -(E / E_0 + control_penalty * <v_w^2> / a_max^2)``, E the perturbation kinetic
      energy at the end of the step, E_0 that of the start (needs ``initial_state="perturbed"``;
      adds ``kinetic_energy`` and ``control_norm`` to ``info``; divergence also when
      ``E / E_0 > max_energy_ratio``).
    - ``control_penalty`` (1), ``max_energy_ratio`` (1e4): of the quadratic reward.
    - ``render_mode`` (None or "rgb_array"): frames of u' (x-y plane{plane}) and the wall
      velocities, drawn with matplotlib's Agg canvas.

    Unknown keyword arguments raise ``TypeError``; invalid values raise ``ValueError``.
    ``reset`` takes no options.

    ## Version History

    - v0: initial version.
"""


DRAG_DOC = (
    "Lower the drag of 2D plane channel flow with wall blowing/suction (``ChannelDrag-v0``).\n"
    + DOC_COMMON.format(
        z_text="", fourier_text="",
        grid=wrap_doc(
            "Defaults from the seed (Min et al.): Re = 2000, a 4 pi x 2 box (alpha = 0.5), "
            "32 x 65 points, but dt = 0.005 (the seed's dt = 0.01 is unstable with SBDF2 and "
            "CNAB2 for the a = 0.25 wave)."
        ),
        act_shape="(2, n_act)", act_axes="", obs_shape="(2, n_obs)", obs_axes="",
        turb="", n_steps=1000, episode_time=100,
        cfl_note="",
        extra_args="", nx=32, nz_text="", ny=65, dt=0.005, ci=20, n_def=32, plane="",
    )
)

DRAG_3D_DOC = (
    "Lower the drag of 3D plane channel flow with wall blowing/suction (``ChannelDrag3D-v0``).\n"
    + DOC_COMMON.format(
        z_text=" and z", fourier_text=" x Fourier",
        grid=wrap_doc(
            "The seed's turbulent box is 4 pi x 2 x 4 pi / 3 (beta = 1.5) at Re = 2000; the "
            "default here is a small grid a CPU can step, nx = nz = 16, ny = 41, dt = 0.01 "
            "(the coarser wall spacing of 41 nodes allows it): far too coarse for turbulence, "
            "but a self-consistent laminar/transitional plant; turbulence is ChannelTurbulent-v0."
        ),
        act_shape="(2, n_act, n_act)", act_axes=" (array axes [wall, z, x])",
        obs_shape="(2, n_obs, n_obs)", obs_axes=" (array axes [row, z, x])",
        turb=("``initial_state=\"turbulent\"`` starts from stored turbulent states of the box and grid\n"
              "    (none at these defaults: see ``ChannelTurbulent-v0`` and ``flowenvs prepare``)."),
        n_steps=1000, episode_time=100,
        cfl_note=("\n      Bang-bang actions (jumps of 2 a_max every env step) are not resolved by the\n"
                  "      default ny = 41 and end as diverged within a few h / U_c."),
        extra_args="\n    - ``beta`` (1.5): fundamental spanwise wavenumber, ``Lz = 2 pi / beta`` (4 pi / 3).",
        nx=16, nz_text=", ``nz`` (16)", ny=41, dt=0.01, ci=10, n_def="min(16, nx, nz)", plane=" at z = 0",
    )
)
