"""The gain-scheduled route to high Ra (scripts/rbc_schedule_ramp.py, issue 10): conduction
brought back from the rolls at Ra 1e4 is held by the scheduled LQG through Ra steps, while
the design of the first Ra, not switched, loses it once Ra is well above that design's; the
same for the static local law of the learners' class (``ScheduledLaw``), whose readings must
then lose their plane means (``remove_mean``)."""

from __future__ import annotations

from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

import flowenvs  # noqa: F401
from repo_scripts import load_script


@pytest.fixture(scope="module")
def ramp():
    return load_script("scripts/rbc_schedule_ramp.py")


def test_stages_read_each_stage_before_its_step(ramp):
    # the env steps Ra after the env step that reaches the stage's end: that reading has the new Ra
    a = ramp.parse(["--ra", "1e4,2e4,4e4"])
    starts = np.array([0.2, 0.3, 0.5])
    rec = dict(t=[0.0, 0.1, 0.2, 0.3, 0.4, 0.5], Ra=[1e4, 1e4, 2e4, 4e4, 4e4, 4e4],
               dnu=[1.0, 1e-3, 50.0, 60.0, 2e-3, 5e-4], ke=[2.0, 1e-5, 1e-6, 1e-5, 1e-3, 1e-2],
               amax=[0.0, 1.0, 0.1, 0.2, 0.3, 0.4], diverged=False)
    rows, held_to = ramp.stages(rec, a, starts)
    assert [r["Ra"] for r in rows] == [1e4, 2e4, 4e4]
    assert rows[0]["ke"] == pytest.approx(0.5e-5) and rows[0]["dnu"] == 1e-3 and rows[0]["amax"] == 1.0
    assert rows[1]["ke"] == pytest.approx(0.5e-6) and rows[1]["dnu"] == 50.0  # its only reading
    assert rows[2]["ke"] == pytest.approx(0.5e-2) and rows[2]["amax"] == 0.4
    assert [r["held"] for r in rows] == [True, True, False]  # KE / KE_0 < 1e-4
    assert rows[2]["held_map"]  # Nu - 1 < 1e-3 at the end, though KE says it is not held
    assert held_to == 2e4
    # a divergence in the last stage: not reached, not held
    rows, held_to = ramp.stages(dict(rec, ke=[2.0] + [1e-6] * 5, diverged=True), a, starts)
    assert [r["held"] for r in rows] == [True, True, False] and held_to == 2e4
    # a stage never reached (the episode ended before it)
    short = {k: (v[:3] if isinstance(v, list) else v) for k, v in rec.items()}
    rows, held_to = ramp.stages(dict(short, diverged=True), a, starts)
    assert not rows[1]["reached"] and not rows[2]["reached"] and held_to == 1e4


@pytest.mark.parametrize("sigma, grows", [(-3.0, False), (0.9, False), (1.1, True)])
def test_last_stage_growth_is_the_rate_of_ke(ramp, sigma, grows):
    """The last stage's KE rate is d ln KE / dt over its last quarter (exact for an exponential,
    KE = e^(2 sigma t)); the end is "held" only if the amplitude e-folds less than once over the
    stage (sigma x stage length <= 1), however small the KE."""
    a = ramp.parse(["--ra", "1e4,2e4"])
    starts = np.array([0.5, 1.5])  # the last stage: t 0.5 - 1.5, length 1
    t = np.linspace(0.0, 1.5, 61)
    ke = np.where(t < 0.5, 1.0, 1e-20 * np.exp(2 * sigma * t))
    rec = dict(t=t.tolist(), Ra=np.where(t < 0.5 + 1e-12, 1e4, 2e4).tolist(), dnu=[1e-12] * t.size,
               ke=ke.tolist(), amax=[0.0] * t.size, diverged=False)
    rows, _ = ramp.stages(rec, a, starts)
    assert rows[-1]["ke_rate"] == pytest.approx(2 * sigma, rel=1e-9)
    assert rows[-1]["held"] and rows[-1]["held_map"] is (not grows)


@pytest.mark.parametrize("argv", [["--ra", "2e4,1e4"], ["--ra", "1e4"], ["--ra", "1e4,x"], ["--grid", "64"],
                                  ["--stage-time", "0"], ["--cases", "nope"], ["--sensor-heights", "0.2,x"],
                                  ["--sensor-heights", "0,0.5"], ["--sensor-heights", ","], ["--sensor-heights", ""]])
def test_bad_arguments(ramp, argv):
    with pytest.raises(SystemExit):
        ramp.parse(argv)


@pytest.mark.expensive
def test_scheduled_lqg_holds_through_a_ra_step_the_first_design_does_not(ramp, tmp_path):
    """Rolls at 1e4 -> 1.5e4 -> 3e4 (64 x 33, control time 5e-4; about 40 s).  Measured: the
    scheduled LQG ends the 3e4 stage at KE / KE_0 = 1.0e-20 and Nu - 1 = 1.9e-14 (the
    conduction transient decayed); the 1e4 design kept (its estimator told) reconvects at 3e4
    (KE / KE_0 = 3.0, at the bound); without control conduction is lost at 1.5e4 already
    (KE / KE_0 = 4.8e-2).  (The gain-scheduling test of the default suite is the one Ra step
    of tests/test_lqg_reduced_scheduled.py.)"""
    out = ramp.main(["--ra", "1e4,1.5e4,3e4", "--out", str(tmp_path)])
    sch, kept = out["cases"]["scheduled"], out["cases"]["first design kept"]
    assert sch["held_to"] == 3e4
    top = sch["stages"][-1]
    assert top["ke"] < 1e-18 and abs(top["dnu"]) < 1e-12 and top["held_map"]
    assert kept["held_to"] == 1.5e4 and kept["stages"][-1]["ke"] > 1.0
    zero = out["cases"]["zero after the first stage"]
    assert zero["held_to"] == 1e4 and zero["stages"][1]["ke"] > 1e-2  # lost at 1.5e4 without control
    assert (tmp_path / "schedule_ramp.png").exists()


@pytest.mark.expensive
def test_scheduled_lqg_reaches_1e5_in_small_steps_not_in_steps_of_1e4(ramp, tmp_path):
    """48 actuators, 64 x 33, control time 5e-4, stages of 0.2 diffusion times (about 4-5
    minutes, most of it the 35 designs).  Measured (2026-12-24): with steps of 5e3 above 8e4
    the scheduled LQG holds 1e5 (the last stage ends at KE / KE_0 = 2.4e-20, Nu - 1 = 2.0e-15,
    KE decaying at 17.7 per diffusion time); with steps of 1e4 it ends the 9e4 stage at
    KE / KE_0 = 1.1e-7 and loses 1e5 (KE / KE_0 = 54, at the bound), although the 1e5 design
    is linearly stable at every wavenumber there: each larger step leaves a larger uniform
    transient in the float32 readings, whose rounding the loop amplifies
    (test_a_ra_step_is_benign_to_the_scheduled_lqg_on_float64_readings): on float64 readings
    the steps of 1e4 hold 1e5 (the last stage ends at KE / KE_0 = 4.0e-36, the 9e4 stage at
    1.5e-24; about 90 s more)."""
    low = "1e4,1.5e4,2e4,3e4,4e4,5e4,6e4,7e4,8e4"
    common = ["--stage-time", "0.2", "--n-act", "48", "--cases", "scheduled"]
    fine = ramp.main(["--ra", low + ",8.5e4,9e4,9.5e4,1e5", *common, "--out", str(tmp_path / "fine")])
    coarse = ramp.main(["--ra", low + ",9e4,1e5", *common, "--out", str(tmp_path / "coarse")])
    assert list(fine["cases"]) == ["scheduled"]
    fine, coarse = fine["cases"]["scheduled"], coarse["cases"]["scheduled"]
    assert fine["held_to"] == 1e5
    top = fine["stages"][-1]
    assert top["ke"] < 1e-18 and abs(top["dnu"]) < 1e-12 and top["held_map"] and top["ke_rate"] < -10
    assert coarse["held_to"] == 9e4
    assert 1e-8 < coarse["stages"][-2]["ke"] < 1e-4  # held, but grown after the step from 8e4
    assert not coarse["stages"][-1]["held"] and coarse["stages"][-1]["amax"] >= 1.0
    exact = ramp.main(["--ra", low + ",9e4,1e5", *common, "--obs-dtype", "float64", "--out", str(tmp_path / "f64")])
    assert exact["observation_dtype"] == "float64"
    exact = exact["cases"]["scheduled"]
    assert exact["held_to"] == 1e5 and exact["stages"][-1]["held_map"]
    assert exact["stages"][-1]["ke"] < 1e-30 and exact["stages"][-2]["ke"] < 1e-20


def test_plane_means_removed_change_only_saturated_actions():
    """``ScheduledLaw(remove_mean=True)``: the law of the fluctuations.  Unsaturated, a uniform
    offset of the readings shifts the raw law's action by the uniform -sum(K_i c_i) / theta_max,
    which the env's mean removal takes out again (the same applied wall temperature); where the
    offset saturates every point, the raw law applies nothing after the mean removal and the law
    of the fluctuations is unchanged."""
    from flowenvs.controllers import ProportionalController, ScheduledLaw

    env = gym.make("RBCSuppress-v0")
    K = np.array([12.0, 34.0, 13.0])
    law = ProportionalController.from_env(env, gains=K)
    raw, flat = ScheduledLaw({1e4: law}, Ra=1e4), ScheduledLaw({1e4: law}, Ra=1e4, remove_mean=True)
    rng = np.random.default_rng(3)
    f = 1e-3 * rng.standard_normal((2,) + env.observation_space.shape)
    f -= f.mean(axis=2, keepdims=True)
    c = np.array([2e-3, -1e-3, 5e-4])[None, :, None]
    a_flat, a_raw, a_f = flat.predict(f + c)[0], raw.predict(f + c)[0], law.predict(f)[0]
    np.testing.assert_allclose(a_flat, a_f, rtol=0, atol=1e-7)
    np.testing.assert_allclose(a_raw - a_f, -(K @ c[0, :, 0]) / env.unwrapped.config.theta_max, rtol=1e-4, atol=1e-7)
    np.testing.assert_allclose(flat.predict((f + c)[0])[0], a_f[0], rtol=0, atol=1e-7)  # one observation
    big = f + 2.0  # every point beyond the bound
    assert np.all(raw.predict(big)[0] == -1.0)
    np.testing.assert_allclose(flat.predict(big)[0], a_f, rtol=0, atol=1e-7)
    assert "remove_mean=True" in repr(flat)


def test_scheduled_law_switches_to_the_nearest_log_ra():
    from flowenvs.controllers import ProportionalController, ScheduledLaw

    env = gym.make("RBCSuppress-v0")
    lo, hi = (ProportionalController.from_env(env, gain=g) for g in (1.0, 5.0))
    s = ScheduledLaw({2e4: hi, 1e4: lo}, Ra=1e4)
    obs = np.full(env.observation_space.shape, 1e-3)
    assert s.active is lo and s.predict(obs)[0][0] == pytest.approx(-1e-3 / 1.5)
    s.set_rayleigh(1.41e4)  # below sqrt(1e4 * 2e4) = 1.414e4
    assert s.active is lo
    s.set_rayleigh(1.42e4)
    assert s.active is hi and s.predict(obs)[0][0] == pytest.approx(-5e-3 / 1.5)
    with pytest.raises(ValueError, match="at least one"):
        ScheduledLaw({}, Ra=1e4)
    with pytest.raises(ValueError, match="keeps an estimator"):
        ScheduledLaw({1e4: SimpleNamespace(estimator_memory=lambda: None)}, Ra=1e4)
    with pytest.raises(ValueError, match="positive and finite"):
        s.set_rayleigh(-1.0)


def test_scheduled_local_law_holds_2e4_from_the_rolls(ramp, tmp_path):
    """The learners' class along the report's route (rolls at 1e4 -> 1.5e4 -> 2e4, 64 x 33 at the
    learners' control time 2e-3; 28-40 s with numpy's step, 13 s with the compiled kernels, so in
    the default suite again).  Measured
    2026-12-24: the law designed at each Ra with the plane means of its readings removed ends
    the stages at KE / KE_0 = 9.4e-21, 1.3e-16, 8.6e-15 (Nu - 1 = 2.5e-14 at the end), its action
    below 9e-7 of the bound after the first stage; the same laws on the raw readings saturate every point in the conduction transient
    of the first Ra step (so apply nothing) and are lost at 2e4 (KE / KE_0 at the end 2.1 on one
    machine, 0.77 on another and 0.90 there with numpy's step: a saturated regrowth, whose value at
    a given time the round-off moves; Nu - 1 1.3-1.7); the 1e4 design
    kept, means removed, is lost at 2e4 (0.42), where it is linearly unstable."""
    out = ramp.main(["--ra", "1e4,1.5e4,2e4", "--dt", "4e-4", "--cases", "local", "--out", str(tmp_path)])
    flat = out["cases"]["local law scheduled, plane means removed"]
    assert flat["held_to"] == 2e4 and flat["stages"][-1]["held_map"]
    assert flat["stages"][-1]["ke"] < 1e-13 and abs(flat["stages"][-1]["dnu"]) < 2e-13
    assert max(r["amax"] for r in flat["stages"][1:]) < 1e-6
    raw = out["cases"]["local law scheduled"]
    assert raw["stages"][1]["amax"] >= 1.0 and raw["held_to"] == 1.5e4
    assert raw["stages"][2]["ke"] > 0.1 and not raw["stages"][2]["held_map"]  # convection is back
    kept = out["cases"]["local law, first design kept, plane means removed"]
    assert kept["held_to"] == 1.5e4 and kept["stages"][2]["ke"] > 0.1


NINE = ",".join(f"{0.1 * i:.1f}" for i in range(1, 10))

WINDOW_ONE_ROUTE = {
    1e4: "ppo9-local-seed2", 1.5e4: "ppo9-ra15k-seed2", 2e4: "ppo9-ra20k-seed2", 2.25e4: "ars9-ra22k-seed2",
    2.5e4: "ars9-ra25k-seed2", 3e4: "ars9-ra30k-seed0", 3.5e4: "ars9-ra40k-seed1", 4e4: "ars9-ra40k-seed1",
    4.5e4: "ars9-ra45k-seed2", 4.75e4: "ars9-ra475k-seed2", 5e4: "ars9-ra475k-seed2", 5.25e4: "ars9-ra525k-seed0"}
"""The shipped nine-plane learners of one reading per point (a window of 1) along the route to
5.25e4, one per Ra; their laws act on any number of points, so both routes below start so."""


def shipped_law_rates(want, **kw):
    """``(rate, unreached)``: each shipped RBCSuppress-v0 law's largest linear rate on the modes
    it reaches at each ``(name, Ra)`` of ``want`` (the 64 x 33 plant at the learners' control
    time, the nine sensor planes, more env keywords ``kw``), and per Ra the modes the lines do
    not resolve with their open-loop rates (``unresolved_growth``: whatever the law)."""
    from flowenvs.benchmark import SHIPPED_MODELS
    from flowenvs.controllers import ProportionalController
    from flowenvs.controllers.sb3_agent import SB3Agent

    rate, unreached = {}, {}
    for name, ra in want:
        env = gym.make("RBCSuppress-v0", Ra=ra, nx=64, nz=33, dt=4e-4, control_interval=5, initial_state="modes",
                       sensor_heights=tuple(float(z) for z in NINE.split(",")), **kw)
        ks, sigma = ProportionalController.law_growth(env, SB3Agent.load(SHIPPED_MODELS / "RBCSuppress-v0" / name,
                                                                         env=env).local_gains(env))
        if ra not in unreached:
            unreached[ra] = ProportionalController.unresolved_growth(env)
        rate[name, ra] = sigma[~np.isin(ks, unreached[ra][0])].max()
    return rate, unreached


def test_shipped_nine_plane_learners_hold_7p5e4_from_the_rolls_along_the_route(ramp, tmp_path):
    """The shipped chain of nine-plane learners (training seed 2 of 3: PPO at 1e4 from the rolls,
    at 1.5e4 and 2e4 from small perturbations, the last with the log-quadratic reward, then ARS
    from that law at 2.25e4, from that at 2.5e4, at 3e4 and, with smaller search steps, at 4e4
    and 4.5e4, with longer episodes and a falling step at 4.75e4 and 5.25e4, and with a sensor
    window of 3 points at 5.5e4, from that at 6e4, 6.5e4 and, with half the steps, 6.75e4, and
    with a mirror-symmetric window from the 6.5e4 law folded at 7e4 and from that at 7.25e4 and 7.5e4,
    and at 7.5e4 once more with half the steps; docs/learners.md), switched by Ra along
    the report's route with the plane means of their readings removed, holds conduction from the
    rolls to 7.5e4 (the 4e4 law at 3.5e4 as well, the 4.75e4 law at 5e4, the window-3 laws at
    5.75e4 and 6.25e4); on the raw readings it is lost at the first Ra step.  Measured 2026-12-25, the linear policies acting in float64
    (SB3Agent.affine_law): KE / KE_0 2.2e-12, 1.7e-15, 8.1e-15, 1.9e-15, 1.0e-16, 5.4e-16, 8.9e-16,
    6.1e-14, 2.8e-12, 3.8e-15, 7.2e-15, 4.2e-14, 1.4e-15, 1.5e-14, 2.7e-15, 1.8e-13, 5.3e-15,
    1.4e-14, 1.4e-14, 6.4e-14, 1.1e-16 at the stages' ends (Nu - 1 1.8e-15 at the end, KE rate -20.8; through torch's float32 the route to 4.5e4 ended on a floor,
    3.8e-14, rate -2.2), raw 1.8e-10 then 0.18.  Each learner's own law is linearly stable at its Ra
    (PPO at 2e4 -4.2, ARS at 2.25e4 -16.1, at 2.5e4 -19.1, at 3e4 -26.8, at 4e4 -10.6, at 4.5e4
    -0.9, at 4.75e4 -8.9 and at 5e4 -3.8, at 5.25e4 -4.3, the window-3 laws at 5.5e4 -10.9 and at
    5.75e4 -4.1, at 6e4 and 6.25e4 -9.8, at 6.5e4 and 6.75e4 -3.4, the half-step one at 6.75e4 -3.8
    and at 7e4 -2.6, the symmetric ones at 7e4 -8.5, at 7.25e4 -2.9 and at 7.5e4 -0.6 and -1.7, per
    diffusion time, on the modes a law reaches) where the one it continued grows (the 1.5e4 learner +15.0 at 2e4,
    the 2.25e4 one +7.5 at 2.5e4, the 2.5e4 one +6.4 at 3e4, the 3e4 one +2.7 at 4e4, the 4e4 one
    +24.1 at 4.5e4, the 4.5e4 one +6.8 at 4.75e4, the 4.75e4 one +11.7 at 5.25e4, the 5.25e4 one
    +9.9 at 5.5e4, the 5.5e4 one +16.0 at 6e4, the 6e4 one +7.1 at 6.5e4, the 6.5e4 one +12.5 at
    7e4, the 7e4 one +4.0 at 7.25e4, the 7.25e4 one +0.3 at 7.5e4).  7.5e4 is above the Ra where
    the plant's k = 16, which the 32 points of the lines do not resolve, turns unstable (74610;
    +1.2 at 7.5e4, whatever the law: test_local_law.py::test_no_law_reaches_the_line_nyquist_mode_which_grows_above_74610):
    the last stage holds because that mode, seeded only through the nonlinear terms, stays far
    below the others within it.  About 20 s."""
    from flowenvs.benchmark import SHIPPED_MODELS

    root = SHIPPED_MODELS / "RBCSuppress-v0"
    names = {**WINDOW_ONE_ROUTE, 5.5e4: "ars9w3-ra55k-seed2", 5.75e4: "ars9w3-ra55k-seed2",
             6e4: "ars9w3-ra60k-seed0", 6.25e4: "ars9w3-ra60k-seed0", 6.5e4: "ars9w3-ra65k-seed2",
             6.75e4: "ars9w3-ra675k-seed1", 7e4: "ars9w3s-ra70k-seed0", 7.25e4: "ars9w3s-ra725k-seed0",
             7.5e4: "ars9w3s-ra75kb-seed2"}
    chain = ",".join(f"{ra:g}={root / name}" for ra, name in names.items())
    out = ramp.main(["--ra", ",".join(f"{ra:g}" for ra in names), "--dt", "4e-4", "--cases", "",
                     "--sensor-heights", NINE, "--schedule-models", chain, "--out", str(tmp_path)])
    (raw,) = [c for n, c in out["cases"].items() if not n.endswith("removed")]
    (flat,) = [c for n, c in out["cases"].items() if n.endswith("plane means removed")]
    assert flat["held_to"] == 7.5e4 and flat["stages"][-1]["held_map"]
    assert flat["stages"][-1]["ke"] < 1e-15 and abs(flat["stages"][-1]["dnu"]) < 1e-14
    assert flat["stages"][-1]["ke_rate"] < -18.0
    assert raw["held_to"] == 1e4 and not raw["stages"][1]["held"]

    # each law's largest linear rate at its Ra and at the next (ars9w3-*: stencils, local_gains (9, 3))
    want = {("ppo9-ra15k-seed2", 2e4): 15.0, ("ppo9-ra20k-seed2", 2e4): -4.2, ("ars9-ra22k-seed2", 2.25e4): -16.1,
            ("ars9-ra22k-seed2", 2.5e4): 7.5, ("ars9-ra25k-seed2", 2.5e4): -19.1, ("ars9-ra25k-seed2", 3e4): 6.4,
            ("ars9-ra30k-seed0", 3e4): -26.8, ("ars9-ra30k-seed0", 4e4): 2.7, ("ars9-ra40k-seed1", 4e4): -10.6,
            ("ars9-ra40k-seed1", 4.5e4): 24.1, ("ars9-ra45k-seed2", 4.5e4): -0.9, ("ars9-ra45k-seed2", 4.75e4): 6.8,
            ("ars9-ra475k-seed2", 4.75e4): -8.9, ("ars9-ra475k-seed2", 5e4): -3.8,
            ("ars9-ra475k-seed2", 5.25e4): 11.7, ("ars9-ra525k-seed0", 5.25e4): -4.3,
            ("ars9-ra525k-seed0", 5.5e4): 9.9, ("ars9w3-ra55k-seed2", 5.5e4): -10.9,
            ("ars9w3-ra55k-seed2", 5.75e4): -4.1, ("ars9w3-ra55k-seed2", 6e4): 16.0,
            ("ars9w3-ra60k-seed0", 6e4): -9.8, ("ars9w3-ra60k-seed0", 6.25e4): -9.8,
            ("ars9w3-ra60k-seed0", 6.5e4): 7.1, ("ars9w3-ra65k-seed2", 6.5e4): -3.4,
            ("ars9w3-ra65k-seed2", 6.75e4): -3.4, ("ars9w3-ra65k-seed2", 7e4): 12.5,
            ("ars9w3-ra675k-seed1", 6.75e4): -3.8, ("ars9w3-ra675k-seed1", 7e4): -2.6,
            ("ars9w3s-ra70k-seed0", 7e4): -8.5, ("ars9w3s-ra70k-seed0", 7.25e4): 4.0,
            ("ars9w3s-ra725k-seed0", 7.25e4): -2.9, ("ars9w3s-ra725k-seed0", 7.5e4): 0.3,
            ("ars9w3s-ra75k-seed0", 7.5e4): -0.6, ("ars9w3s-ra75kb-seed2", 7.5e4): -1.7}
    rate, unreached = shipped_law_rates(want)
    assert rate == pytest.approx(want, abs=0.1)
    assert unreached.pop(7.5e4)[1].max() == pytest.approx(1.22, abs=0.01)  # k = 16 grows there
    assert all(su.max() < -5.0 for _, su in unreached.values())


def test_shipped_48_point_learners_hold_7p75e4_from_the_rolls_along_the_route(ramp, tmp_path):
    """The same route on 48 actuator and sensor points (the LQG's plant that holds 1e5): the
    window-1 learners to 5.25e4 (their laws act on any number of points), then the shipped
    symmetric window-5 laws trained on 48 points (docs/learners.md, "48 actuator and sensor
    points"; the 6e4 law from 5.5e4 to 6.25e4, the 6.5e4 law to 6.75e4, the 6.875e4 law at
    7e4, the 7.25e4, the second 7.5e4 round's, the quarter-step 7.625e4 round's and the
    long-episode 7.75e4 round's laws at theirs), plane means removed, hold conduction from the
    rolls to 7.75e4.  Held for good, not only within the stage as above 74610 on 32 points: the
    plant's modes that 48 points do not resolve (k = 24 on) decay at -446 per diffusion time or
    faster, and every mode the last law reaches decays, k = 1 only just (-0.097; the next, k =
    10, at -1.7).  Measured 2026-12-25 (float64 laws): KE / KE_0 1.6e-11 at the end (after 0.8
    diffusion times at 7.75e4; 5.8e-8 at the end of the 7.625e4 stage), Nu - 1 9.6e-12, the KE
    falling at 19.5 per diffusion time over the last quarter (the modes faster than k = 1, whose
    share of the state the route left small); the laws' rates on the modes they reach (per
    diffusion time): the 5.25e4 law -4.3 at 5.25e4 and +9.9 at 5.5e4, the 6e4 law -9.5 to -3.8
    from 5.5e4 to 6.25e4, the 6.5e4 law -4.9 and -0.5 at 6.5e4 and 6.75e4, the 6.875e4 law -5.4
    at 7e4, the 7.25e4 law -2.9, the 7.5e4 law -3.0 (-1.4 at 7.625e4), the 7.625e4 law -2.7, the
    7.75e4 law -0.1.  About 15-40 s."""
    from flowenvs.benchmark import SHIPPED_MODELS

    root = SHIPPED_MODELS / "RBCSuppress-v0"
    names = {**WINDOW_ONE_ROUTE, 5.5e4: "ars48w5s-ra60k-seed1", 5.75e4: "ars48w5s-ra60k-seed1",
             6e4: "ars48w5s-ra60k-seed1", 6.25e4: "ars48w5s-ra60k-seed1", 6.5e4: "ars48w5s-ra65k-seed1",
             6.75e4: "ars48w5s-ra65k-seed1", 7e4: "ars48w5s-ra6875k-seed0", 7.25e4: "ars48w5s-ra725k-seed2",
             7.5e4: "ars48w5s-ra75kb-seed2", 7.625e4: "ars48w5s-ra7625k-seed2", 7.75e4: "ars48w5s-ra775kl-seed1"}
    chain = ",".join(f"{ra:g}={root / name}" for ra, name in names.items())
    out = ramp.main(["--ra", ",".join(f"{ra:g}" for ra in names), "--dt", "4e-4", "--cases", "", "--n-act", "48",
                     "--sensor-heights", NINE, "--schedule-models", chain, "--out", str(tmp_path)])
    (flat,) = [c for n, c in out["cases"].items() if n.endswith("plane means removed")]
    assert flat["held_to"] == 7.75e4 and flat["stages"][-1]["held_map"]
    assert flat["stages"][-1]["ke"] < 1e-10 and abs(flat["stages"][-1]["dnu"]) < 1e-10
    assert flat["stages"][-1]["ke_rate"] < -15.0

    want = {("ars9-ra525k-seed0", 5.25e4): -4.3, ("ars9-ra525k-seed0", 5.5e4): 9.9,
            ("ars48w5s-ra60k-seed1", 5.5e4): -9.5, ("ars48w5s-ra60k-seed1", 6.25e4): -3.8,
            ("ars48w5s-ra65k-seed1", 6.5e4): -4.9, ("ars48w5s-ra65k-seed1", 6.75e4): -0.5,
            ("ars48w5s-ra6875k-seed0", 7e4): -5.4, ("ars48w5s-ra725k-seed2", 7.25e4): -2.9,
            ("ars48w5s-ra75kb-seed2", 7.5e4): -3.0, ("ars48w5s-ra75kb-seed2", 7.625e4): -1.4,
            ("ars48w5s-ra7625k-seed2", 7.625e4): -2.7, ("ars48w5s-ra775kl-seed1", 7.75e4): -0.1}
    rate, unreached = shipped_law_rates(want, n_act=48, n_obs=48)
    assert rate == pytest.approx(want, abs=0.1)
    assert -0.12 < rate["ars48w5s-ra775kl-seed1", 7.75e4] < -0.08  # stable, only just (k = 1)
    assert max(su.max() for _, su in unreached.values()) < -445.0  # k = 24 on: no law reaches them, none grows


def test_float64_readings_are_the_plants_and_float32_their_rounding():
    """``observation_dtype``: the same plant under the same actions reads the same values, to
    float32's rounding; the box carries the type."""
    envs = [gym.make("RBCSuppress-v0", observation_dtype=d, ra_schedule=((0.004, 1.2e4),))
            for d in ("float32", "float64")]
    assert [e.observation_space.dtype for e in envs] == [np.float32, np.float64]
    obs = [e.reset(seed=3)[0] for e in envs]
    rng = np.random.default_rng(0)
    for _ in range(4):  # across the Ra step at t = 0.004 (two env steps of 2e-3)
        a = rng.uniform(-1, 1, envs[0].action_space.shape).astype(np.float32)
        steps = [e.step(a) for e in envs]
        obs = [s[0] for s in steps]
    assert [s[4]["Ra"] for s in steps] == [1.2e4, 1.2e4]
    o32, o64 = obs
    assert o32.dtype == np.float32 and o64.dtype == np.float64
    np.testing.assert_array_equal(o32, o64.astype(np.float32))
    assert np.abs(o64 - o32).max() > 0  # float64 keeps digits that float32 rounds off
    with pytest.raises(ValueError, match="observation_dtype"):
        gym.make("RBCSuppress-v0", observation_dtype="float16")


def one_step(ramp, Ra0, Ra1, dtype, heights=(0.2, 0.5, 0.8), designs=None):
    """Conduction plus small perturbations (rms theta 1e-8) at Ra0 held by the scheduled LQG (48
    actuators, 64 x 33, control time 5e-4); at t = 0.4 Ra steps to Ra1 and the designs switch.
    Returns KE over its value at the step from then to t = 0.8, that value, and the designs."""
    from flowenvs.controllers import LQGController, ScheduledLQG

    env = gym.make("RBCSuppress-v0", Ra=Ra0, nx=64, nz=33, dt=1e-4, control_interval=5, n_act=48, n_obs=48,
                   initial_state="modes", init_amplitude=1e-8, ra_schedule=((0.4, Ra1),), episode_time=0.8,
                   observation_dtype=dtype, sensor_heights=heights)
    designs = designs or [LQGController.from_env(env, Ra_design=r) for r in (Ra0, Ra1)]
    rec = ramp.episode(env, ScheduledLQG(designs, Ra=Ra0), SimpleNamespace(seed=0), [0.8])  # tells it the Ra step
    assert rec["Ra"][-1] == Ra1
    t, ke = np.array(rec["t"]), np.array(rec["ke"])
    i = np.searchsorted(t, 0.4 - 1e-9)
    return ke[i:] / ke[i], ke[i], designs


@pytest.mark.filterwarnings("ignore:.*too coarse for Ra")  # near conduction only the linear modes matter
def test_a_ra_step_is_benign_to_the_scheduled_lqg_on_float64_readings(ramp):
    """Conduction plus small perturbations at Ra 1e5 (48 actuators, 64 x 33, control time 5e-4),
    held by the scheduled LQG; at t = 0.4 Ra steps to 1.1e5 (the wall temperature difference
    up 10%), and the designs switch.  Measured (2026-12-24), KE after the step over KE at it
    (5.5e-21): on float64 readings at most 2.21 (at +0.08), 2.5e-3 at t = 0.8; on float32
    readings 1.4e13 at its peak: the rounding of readings that now carry the step's uniform
    transient (some 1e-2 of Delta T) feeds the loop noise of some 1e-9 at every wavenumber.
    At 1e5 the step itself hardly excites the perturbations, the readings' precision does (at
    1.2e5 the same step grows them 3.6e5 times on float64 readings too: docs/onset-map.md)."""
    r64, k0, designs = one_step(ramp, 1e5, 1.1e5, "float64")
    r32, k0_32, _ = one_step(ramp, 1e5, 1.1e5, "float32", designs=designs)
    assert k0 < 1e-19 and k0_32 == pytest.approx(k0, rel=1e-3)  # the same state before the step
    assert r64.max() < 3.0 and r64[-1] < 1e-2
    assert r32.max() > 1e12


FIVE_PLANES = (0.1, 0.3, 0.5, 0.7, 0.9)


def test_the_ramp_lqgs_ra_margin_is_set_by_its_sensor_planes():
    """The loop of the ramp's LQG design (64 x 33 model: nz 33, dt 1e-4, 5 solver steps per
    control step) at k = 9, Ra 1.6e5, on plants of another Ra: the interval of plant Ra / design
    Ra over which it stays stable (``robustness.mismatch_limit``).  Measured (2026-12-24):
    0.9984-1.0024 with the default planes (0.2, 0.5, 0.8), whatever the weights (gamma 0.01-10,
    beta 10-1e5, decay rate 0 or 20: at most 0.9979-1.0030), the control time (1e-4 to 5e-4)
    or nz (49); 0.8604-1.0618 with five planes (0.1, 0.3, ..., 0.9).  A loop that tolerates a
    Ra only 0.2% off its design is one that a Ra step's transient mean profile (its thermal
    layer) also throws off: where the ramp stops with three planes (docs/onset-map.md)."""
    from flowenvs import robustness as R

    margins = load_script("scripts/rbc_ra_margin.py")
    Ra, k = 1.6e5, 9

    def off(hs):  # the loop's rate on plants 1% above and below the design Ra
        d = R.Design(nz=33, dt=1e-4, control_interval=5, sensor_heights=hs)
        return [R.closed_loop_growth_rate(k, Ra=Ra, design=d, Ra_plant=Ra * f) for f in (1.01, 0.99)]

    lo3, up3 = margins.margin(k, Ra, (0.2, 0.5, 0.8))
    lo5, up5 = margins.margin(k, Ra, FIVE_PLANES)
    assert 0.998 < lo3 < 0.999 and 1.002 < up3 < 1.003
    assert 0.85 < lo5 < 0.87 and 1.06 < up5 < 1.07
    assert min(off((0.2, 0.5, 0.8))) > 0 and max(off(FIVE_PLANES)) < 0  # unstable on three planes, stable on five


def test_ra_margin_script_writes_the_narrowest_interval(tmp_path):
    """``scripts/rbc_ra_margin.py`` at one Ra on two wavenumbers: the narrowest interval is the
    largest lower and the smallest upper end over k, and a loop stable down to a third of the
    design Ra reads "below 1/3" (at 1e5 on five planes, k = 20: stable from below 1/3 to 1.7365)."""
    margins = load_script("scripts/rbc_ra_margin.py")
    out = margins.main(["--ra", "1e5", "--k", "9,20", "--planes", "0.1,0.3,0.5,0.7,0.9", "--out", str(tmp_path)])
    (row,) = out["rows"]
    (lo9, up9), (lo20, up20) = row["intervals"]
    assert lo9 == lo20 == 0.0 and 1.18 < up9 < 1.20 and 1.73 < up20 < 1.74
    assert row["narrowest"] == (0.0, up9)
    md = (tmp_path / "ra_margin.md").read_text()
    assert "| 0.1, 0.3, 0.5, 0.7, 0.9 | 100000 | below 1/3-1.189" in md and (tmp_path / "ra_margin.png").exists()
    with pytest.raises(SystemExit):
        margins.parse(["--planes", "0.5,1.5"])


@pytest.mark.expensive
@pytest.mark.filterwarnings("ignore:.*too coarse for Ra")  # near conduction only the linear modes matter
def test_five_sensor_planes_hold_a_ra_step_that_three_do_not(ramp):
    """The setting of test_a_ra_step_is_benign_to_the_scheduled_lqg_on_float64_readings one
    step higher, 1.2e5 -> 1.32e5 at t = 0.4, float64 readings (about 30 s).  Measured
    (2026-12-24), KE after the step over KE at it: on the default planes it grows to 3.6e5
    (still growing at t = 0.8); on five planes (0.1, ..., 0.9) it never exceeds its value at
    the step and ends at 4.8e-10 of it (four planes 0.2, 0.4, 0.6, 0.8: 4.2e-10)."""
    three = one_step(ramp, 1.2e5, 1.32e5, "float64")[0]
    five = one_step(ramp, 1.2e5, 1.32e5, "float64", heights=FIVE_PLANES)[0]
    assert three[-1] > 1e5
    assert five.max() <= 1.0 + 1e-9 and five[-1] < 1e-8


@pytest.mark.expensive
@pytest.mark.filterwarnings("ignore:.*too coarse for Ra")
def test_five_sensor_planes_take_the_ramp_past_where_three_lose_it(ramp, tmp_path):
    """From the rolls at 1e4 to 1e5, then steps of 10% every 0.2 diffusion times to 1.77e5
    (48 actuators, 64 x 33, control time 5e-4, float64 readings; about 4 minutes, most of it
    the 2 x 17 designs).  Measured (2026-12-24, the list continued to 5.09e5): on the env's three
    planes the ramp holds 1.21e5 and loses 1.33e5; on five (0.1, 0.3, ..., 0.9) it holds to
    2.61e5, the 1.77e5 stage ending at KE / KE_0 = 5.3e-30."""
    ras = "1e4,1.5e4,2e4,3e4,4e4,5e4,6e4,7e4,8e4,9e4,1e5,1.1e5,1.21e5,1.33e5,1.46e5,1.61e5,1.77e5"
    common = ["--ra", ras, "--stage-time", "0.2", "--n-act", "48", "--cases", "scheduled", "--obs-dtype", "float64"]
    three = ramp.main([*common, "--out", str(tmp_path / "three")])["cases"]["scheduled"]
    five = ramp.main([*common, "--sensor-heights", ",".join(map(str, FIVE_PLANES)), "--out", str(tmp_path / "five")])
    assert five["sensor_heights"] == list(FIVE_PLANES)
    five = five["cases"]["scheduled"]
    assert three["held_to"] == 1.21e5
    assert five["held_to"] == 1.77e5 and five["stages"][-1]["held_map"] and five["stages"][-1]["ke"] < 1e-25
