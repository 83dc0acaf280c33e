"""The 2D controlled-onset map (scripts/rbc_onset_map.py, issue 10): a trained model given by its
folder (``--model``) runs as a row of the map, labelled with the Ra it was trained at."""

from __future__ import annotations

import gymnasium as gym
import pytest

import flowenvs  # noqa: F401
from repo_scripts import ROOT, load_script

pytest.importorskip("stable_baselines3")


def test_a_model_given_by_its_folder_is_a_row_of_the_map():
    """The shipped PPO seed 0 (trained at Ra 1e4) through ``--model``: it brings the rolls of seed 0
    back to conduction at Ra 1e4 (final Nu - 1 = 2.0e-8 in docs/onset-map.md)."""
    onset = load_script("scripts/rbc_onset_map.py")
    path = ROOT / "src" / "flowenvs" / "models" / "RBCSuppress-v0" / "ppo-local-seed0"
    a = onset.parse(["--ra", "1e4", "--model", str(path)])
    env = gym.make("RBCSuppress-v0", Ra=1e4, **onset.env_kwargs(a))
    rows = dict((name, make) for name, make in onset.controllers(env, a))
    label = "learner ppo-local-seed0 (trained at Ra 10000)"
    assert label in rows, list(rows)
    r = onset.summarise(onset.episode(env, rows[label](), seed=0))
    assert r["held"] and not r["diverged"]
    assert r["final"] < 1e-6
    assert r["reduction_pct"] > 80.0  # 87% in the map


def test_local_law_scan_runs_the_laws_it_lists(tmp_path):
    """scripts/rbc_local_law_scan.py at Ra 1e4, one start: the zero law leaves the steady rolls
    (Nu = 2.60), the law (10, 30, 12) takes them to conduction, and the one random law is the
    first draw of its seed."""
    import json

    scan = load_script("scripts/rbc_local_law_scan.py")
    scan.main(["--ra", "1e4", "--random", "1", "--members", "1", "--gains", "10,30,12", "--out", str(tmp_path)])
    rec = json.loads((tmp_path / "local_laws_ra10000_rolls.json").read_text())
    zero, law, drawn = rec["laws"]
    assert zero["K"] == [0.0, 0.0, 0.0] and zero["held"] == 0
    assert abs(zero["nu1_med"] - 1.598) < 1e-3
    assert law["K"] == [10.0, 30.0, 12.0] and law["held"] == 1 and law["nu1_max"] < 1e-8
    assert drawn["K"] == [float(k) for k in scan.draws(1, 0)[0]]
    assert (tmp_path / "local_laws_ra10000_rolls.md").read_text().count("\n| ") == 4  # header + 3 laws


def test_late_growth_and_the_held_test_in_closed_form():
    """``late_growth`` is the rate of an exponential (the last quarter only); ``holds`` calls a
    final Nu - 1 below 1e-3 held only where it does not grow by more than e per episode."""
    import numpy as np

    onset = load_script("scripts/rbc_onset_map.py")
    dt, t = 2e-3, 2e-3 * np.arange(1, 301)
    grow = 1e-9 * np.exp(8.0 * t)
    assert abs(onset.late_growth(grow, dt) - 8.0) < 1e-9
    kink = np.where(t < 0.45, 1e-6 * np.exp(-20.0 * t), 1e-6 * np.exp(-20.0 * 0.45 + 3.0 * (t - 0.45)))
    assert abs(onset.late_growth(kink, dt) - 3.0) < 1e-9  # only the last quarter (t > 0.45) counts
    assert np.isnan(onset.late_growth(np.zeros(300), dt))  # conduction to round-off: no rate
    T = t[-1]
    assert not onset.holds(grow[-1], 8.0, T, False) and grow[-1] < onset.HELD  # small but growing
    assert onset.holds(2.5e-7, 0.0, T, False)  # a small steady flow is held
    assert onset.holds(2.5e-7, 0.99 / T, T, False) and not onset.holds(2.5e-7, 1.01 / T, T, False)
    assert onset.holds(0.0, float("nan"), T, False)
    assert not onset.holds(2e-3, -5.0, T, False) and not onset.holds(1e-5, -5.0, T, True)


def test_slow_growth_below_the_threshold_is_not_held():
    """The static law (10, 30, 12) at Ra 1.5e4 from small perturbations (rms theta 1e-6, 1.2
    diffusion times): Nu - 1 ends far below 1e-3, so the old test (final value only) called it
    held, but it grows, at twice the closed-loop growth rate of the DNS's own discrete linear
    model (sample-and-hold over the control interval included) of the two unstable wavenumbers
    k = 4 and 5 (Nu - 1 is quadratic in the amplitude): not held.  At Ra 1e4 every wavenumber of
    the same loop decays and the law holds."""
    import numpy as np

    from flowenvs.controllers import ProportionalController
    from flowenvs.linear.rbc_statespace import discrete_model

    onset = load_script("scripts/rbc_onset_map.py")
    env = gym.make("RBCSuppress-v0", Ra=1.5e4, initial_state="modes", init_amplitude=1e-6, episode_time=1.2)
    cfg, p = env.unwrapped.config, env.unwrapped.params
    K = np.array([[10.0, 30.0, 12.0]])

    def sigma(Ra, k):
        m = discrete_model(Ra, p.Pr, k, nz=cfg.nz, dt=cfg.dt, scheme=p.scheme, control_interval=cfg.control_interval)
        lam = np.abs(np.linalg.eigvals(m.A - m.B @ K @ m.C)).max()
        return np.log(lam) / (cfg.dt * cfg.control_interval)

    s15 = np.array([sigma(1.5e4, n * p.alpha_x) for n in range(1, 16)])  # the 32 actuators resolve n <= 15
    unstable = s15[s15 > 0]
    assert list(np.flatnonzero(s15 > 0) + 1) == [4, 5]
    agent = ProportionalController.from_env(env, gains=(10.0, 30.0, 12.0))
    for seed in (0, 1):
        r = onset.summarise(onset.episode(env, agent, seed=seed))
        assert r["final"] < 1e-5 and not r["diverged"]
        assert 2 * unstable.min() <= r["growth_late"] <= 2 * unstable.max(), (r["growth_late"], 2 * unstable)
        assert r["growing"] and not r["held"]
    assert max(sigma(1e4, n * p.alpha_x) for n in range(1, 16)) < -20.0
    env = gym.make("RBCSuppress-v0", Ra=1e4, initial_state="modes", init_amplitude=1e-6, episode_time=1.2)
    r = onset.summarise(onset.episode(env, ProportionalController.from_env(env, gains=(10.0, 30.0, 12.0)), seed=0))
    assert r["held"] and not r["growing"] and r["final"] < 1e-12


def test_only_keeps_the_controllers_it_names():
    """``--only TEXT`` (repeatable, case-insensitive) keeps the rows whose name contains TEXT."""
    onset = load_script("scripts/rbc_onset_map.py")
    env = gym.make("RBCSuppress-v0")
    a = onset.parse(["--ra", "1e4", "--only", "LOCAL law", "--only", "lqg full"])
    assert [n for n, _ in onset.controllers(env, a)] == ["LQG full", "LQG full, scaled", "local law, linear design"]
    assert [n for n, _ in onset.controllers(env, onset.parse(["--only", "no such row"]))] == []


def test_curriculum_learners_hold_1p5e4_where_their_sources_grow():
    """The shipped curriculum learners (``ppo-ra15k-seedS``: the 1e4 learners continued at Ra
    1.5e4, docs/learners.md) hold conduction at 1.5e4 from small perturbations (rms theta 1e-4,
    the onset map's start) for training seeds 0 and 2, where their 1e4 sources grow; seed 1 does
    not.  Seed 0's law, probed as an agent, is the static local law K = (9.92, 33.40, 8.96) whose
    discrete linear model decays at -1.07 per diffusion time (the least stable wavenumber k = 5);
    over the map's 0.6 diffusion times the DNS's Nu - 1 decays faster (-3.13, -3.34: the faster
    modes are not gone yet), over 1.2 at twice that rate (measured -2.17 against 2 sigma = -2.14;
    -2.14 over 2.4)."""
    import numpy as np

    from flowenvs.benchmark import SHIPPED_MODELS
    from flowenvs.controllers import ProportionalController
    from flowenvs.controllers.sb3_agent import SB3Agent

    onset = load_script("scripts/rbc_onset_map.py")
    env = gym.make("RBCSuppress-v0", Ra=1.5e4, initial_state="modes", init_amplitude=1e-4)
    load = lambda name: SB3Agent.load(SHIPPED_MODELS / "RBCSuppress-v0" / name, env=env)  # noqa: E731
    runs = {name: [onset.summarise(onset.episode(env, load(name), seed=s)) for s in (0, 1)]
            for name in ("ppo-ra15k-seed0", "ppo-ra15k-seed2", "ppo-ra15k-seed1", "ppo-local-seed0", "ppo-local-seed2")}
    for name in ("ppo-ra15k-seed0", "ppo-ra15k-seed2"):
        assert all(r["held"] and r["final"] < 1e-6 and r["growth_late"] < -2.0 for r in runs[name]), name
    assert not any(r["held"] for r in runs["ppo-ra15k-seed1"])
    assert all(r["growth_late"] > 10.0 for r in runs["ppo-local-seed0"])  # grows (15.5, 17.5)
    assert all(r["final"] > 1.0 for r in runs["ppo-local-seed2"])  # convects

    K = load("ppo-ra15k-seed0").local_gains(env)  # one gain per plane, the same at every point
    ks, sigma = ProportionalController.law_growth(env, K)
    assert -1.2 < sigma.max() < -0.9 and ks[np.argmax(sigma)] == 5.0, (K, sigma.max())
    env = gym.make("RBCSuppress-v0", Ra=1.5e4, initial_state="modes", init_amplitude=1e-4, episode_time=1.2)
    r = onset.summarise(onset.episode(env, SB3Agent.load(SHIPPED_MODELS / "RBCSuppress-v0" / "ppo-ra15k-seed0", env=env)))
    assert abs(r["growth_late"] / (2 * sigma.max()) - 1.0) < 0.03, (r["growth_late"], sigma.max())


def test_lqg_weights_scan_records_the_demand(tmp_path):
    """scripts/rbc_lqg_weights.py at Ra 1e4 from the rolls (seed 0): the package's design brings
    them back to conduction, saturated at first (demand 3.8 times the bound at the first env step,
    final Nu - 1 4.2e-9 in docs/onset-map.md); the least-effort design (large gamma, no decay rate)
    asks for less at first (2.1) and does not (0.99)."""
    import json

    scan = load_script("scripts/rbc_lqg_weights.py")
    rows = {}
    for gamma, rate in (("0.1", "20"), ("1e5", "0")):
        out = tmp_path / gamma
        scan.main(["--ra", "1e4", "--gammas", gamma, "--decay-rates", rate, "--saturation", "clip", "--out", str(out)])
        (rows[gamma],) = json.loads((out / "lqg_weights.json").read_text())["rows"]
        assert (out / "lqg_weights.md").read_text().count("\n| 10000 |") == 1
    package, least = rows["0.1"], rows["1e5"]
    assert package["gamma"] == 0.1 and package["decay_rate"] == 20.0 and least["decay_rate"] == 0.0
    assert package["held"] and package["final"] < 1e-7
    assert 0.1 < package["sat"] < 0.5  # 24% of the steps saturated
    assert not least["held"] and least["final"] > 0.5 and least["sat"] > 0.9
    # both beyond the bound from the first step, the least-effort design less so (3.82, 2.15)
    assert package["demand_first"] > least["demand_first"] > 1.0
    assert abs(package["demand_first"] / 3.82 - 1) < 0.01 and abs(least["demand_first"] / 2.146 - 1) < 0.01


def test_actuator_count_and_sensor_planes_reach_the_env():
    """``--n-act`` sets the actuator and sensor points, ``--sensor-heights`` the planes; bad values
    are argument errors."""
    onset = load_script("scripts/rbc_onset_map.py")
    kw = onset.env_kwargs(onset.parse(["--ra", "1e5", "--n-act", "48", "--sensor-heights", "0.1,0.3,0.5,0.7,0.9"]))
    assert kw["n_act"] == kw["n_obs"] == 48 and kw["sensor_heights"] == (0.1, 0.3, 0.5, 0.7, 0.9)
    cfg = gym.make("RBCSuppress-v0", Ra=1e4, **kw).unwrapped.config
    assert cfg.observation_shape == (5, 48) and cfg.action_shape == (48,)
    assert "sensor_heights" not in onset.env_kwargs(onset.parse([]))
    for argv in (["--sensor-heights", "0.2,1.0"], ["--sensor-heights", "a"], ["--n-act", "1"]):
        with pytest.raises(SystemExit):
            onset.parse(argv)


def test_models_that_cannot_run_on_the_maps_env_stop_it_before_any_episode(capsys):
    """A learner of three sensor planes given with ``--model`` on a map with five:
    ``check_models`` raises at once, naming the shapes; on the env's own planes it loads and
    passes.  ``--learners`` (every shipped model of the env) leaves out, with a note, the shipped
    models of other planes: the three-plane ones on a map of five, the nine-plane ones on the
    default map."""
    from flowenvs.benchmark import SHIPPED_MODELS

    onset = load_script("scripts/rbc_onset_map.py")
    model = ["--ra", "1e4", "--model", str(SHIPPED_MODELS / "RBCSuppress-v0" / "ppo-local-seed0")]
    with pytest.raises(ValueError, match=r"trained on local observations \(3, 1\); this env gives \(5, 1\)"):
        onset.check_models(onset.parse([*model, "--sensor-heights", "0.1,0.3,0.5,0.7,0.9"]))
    onset.check_models(onset.parse(model))
    env = gym.make("RBCSuppress-v0", nx=16, nz=17, n_act=8, n_obs=8)
    five = onset.parse(["--ra", "1e4", "--learners", "--sensor-heights", "0.1,0.3,0.5,0.7,0.9"])
    env5 = gym.make("RBCSuppress-v0", nx=16, nz=17, n_act=8, n_obs=8, sensor_heights=(0.1, 0.3, 0.5, 0.7, 0.9))
    assert not [n for n, _ in onset.controllers(env5, five) if n.startswith("learner ")]
    assert "learner ppo-local-seed0 left out: trained with sensor planes (0.2, 0.5, 0.8)" in capsys.readouterr().err
    names = [n for n, _ in onset.controllers(env, onset.parse(["--ra", "1e4", "--learners"]))]
    assert "learner ppo-local-seed0" in names and "learner ppo9-local-seed2" not in names
    assert "learner ppo9-local-seed2 left out" in capsys.readouterr().err


def test_a_cell_not_held_gives_the_reduction_only_where_there_is_one_to_give():
    """The per-start cell: bold where held; where not, the reduction against the start, else against
    zero control of the same Ra, else (a map of one row, ``--only``) just that it was not held."""
    onset = load_script("scripts/rbc_onset_map.py")
    r = dict(final=2e-3, mean=1e-2, held=False, diverged=False, reduction_pct=float("nan"))
    assert onset.fmt(r) == "2.0e-03 / 1.0e-02 (not held)"
    assert onset.fmt({**r, "vs_zero_pct": 40.0}) == "2.0e-03 / 1.0e-02 (40%)"
    assert onset.fmt({**r, "reduction_pct": 75.0, "vs_zero_pct": 40.0}) == "2.0e-03 / 1.0e-02 (75%)"
    assert onset.fmt({**r, "diverged": True}) == "2.0e-03 / 1.0e-02 (diverged)"
    assert onset.fmt({**r, "held": True, "final": 1e-9}) == "**1.0e-09 / 1.0e-02**"
