"""``flowenvs benchmark`` (tiny runs) and trained models as agents (loading by path)."""

from __future__ import annotations

import csv
import json
import math
import pickle
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import flowenvs  # noqa: F401  (registers the ids)
from flowenvs.benchmark import QUICK, find_models
from flowenvs.agents import make_agent
from flowenvs.cli import main
from flowenvs.core import kernels
from flowenvs.registration import ENV_TABLE
from repo_scripts import load_script

ROOT = Path(__file__).resolve().parents[1]


def _bench(tmp_path, *extra):
    out = tmp_path / "bench"
    rc = main(["benchmark", "--out", str(out), "--results", str(tmp_path / "no-models"), "--quiet", *extra])
    assert rc == 0
    return out, json.loads((out / "results.json").read_text())


def test_benchmark_tiny_run(tmp_path, capsys):
    out, rec = _bench(
        tmp_path, "--env", "RBCSuppress-v0", "--env", "RBCLinear-v0", "--quick", "--seeds", "1",
        "--kw", "episode_time=0.01",
    )
    printed = capsys.readouterr().out
    assert "QUICK mode" in printed and "| agent |" in printed
    for name in ("table.md", "table.csv", "results.json", "returns.png",
                 "timeseries_RBCSuppress-v0.png", "timeseries_RBCLinear-v0.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    # provenance and settings beside the results
    assert rec["package_version"] == flowenvs.__version__ and "git_commit" in rec["provenance"]
    assert rec["provenance"]["kernels"] == ("numba " + kernels._nb.__version__ if kernels.enabled() else "numpy")
    assert rec["seeds"] == [0] and rec["quick"] is True
    env = rec["envs"]["RBCSuppress-v0"]
    assert env["env_kwargs"] == {**QUICK["RBCSuppress-v0"], "episode_time": 0.01}
    assert env["env_config"]["nx"] == 32
    expected = {"zero", "proportional", "local_law", "lqg", "lqg_reduced"}
    for env_id in ("RBCSuppress-v0", "RBCLinear-v0"):
        m = rec["envs"][env_id]["metrics"]
        assert expected <= set(m), (env_id, sorted(m))
        assert "travelling_wave" not in m  # channel-only
        for per_seed in m.values():
            (e,) = per_seed
            assert e["steps"] == 5 and math.isfinite(e["return"]) and not e["diverged"]
            assert set(e) >= {"final_nu_minus_1", "time_to_nu_1e-2", "control_power", "final_theta_rms"}
    zero = rec["envs"]["RBCSuppress-v0"]["metrics"]["zero"][0]
    assert zero["control_power"] == 0.0 and zero["time_to_nu_1e-2"] == "inf" and zero["final_nu_minus_1"] > 1.0
    with open(out / "table.csv") as f:
        rows = list(csv.DictReader(f))
    assert {r["env_id"] for r in rows} == {"RBCSuppress-v0", "RBCLinear-v0"}
    assert "| zero |" in (out / "table.md").read_text()


def test_benchmark_same_initial_states_for_every_agent(tmp_path, monkeypatch):
    """Every agent's episode of seed i starts from the state of a single env reset with
    seed i: the observations each agent is handed at episode start are recorded."""
    import flowenvs.agents

    class FirstObs:  # the agent, recording the observations of its episode starts
        def __init__(self, agent):
            self.agent, self.first = agent, []

        def reset(self):
            if hasattr(self.agent, "reset"):
                self.agent.reset()

        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            if episode_start is not None and np.all(episode_start):
                self.first.append(np.array(obs, copy=True))
            return self.agent.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)

    seen = {}
    for name in ("zero", "proportional"):
        factory = flowenvs.agents.AGENTS[name]
        monkeypatch.setitem(flowenvs.agents.AGENTS, name,
                            lambda env, opts, f=factory, n=name: seen.setdefault(n, FirstObs(f(env, opts))))
    kw = dict(nx=8, alpha_x=1.0, episode_time=0.004)
    _, rec = _bench(tmp_path, "--env", "RBCLinear-v0", "--seeds", "2", "--agent", "zero", "--agent", "proportional",
                    "--no-shipped", *(f"--kw={k}={v}" for k, v in kw.items()))
    m = rec["envs"]["RBCLinear-v0"]["metrics"]
    assert list(m) == ["zero", "proportional"] and rec["seeds"] == [0, 1]
    assert m["zero"][0]["return"] != m["zero"][1]["return"]  # two growing modes: seeds differ
    assert m["zero"][0]["return"] != m["proportional"][0]["return"]  # and the agents act differently
    (z,), (p,) = seen["zero"].first, seen["proportional"].first  # one batched episode each
    assert z.shape == p.shape == (2, 3, 4)
    np.testing.assert_array_equal(z, p)  # the same start for both agents, member by member
    env = gym.make("RBCLinear-v0", **kw)
    for i in range(2):
        obs, info = env.reset(seed=i)
        np.testing.assert_array_equal(z[i], obs)  # member i is a single env reset with seed i
        assert info["theta_rms"] == pytest.approx(1e-2, rel=1e-12)  # init_amplitude
    env.close()
    assert np.abs(z[0] - z[1]).max() > 0.1 * np.abs(z).max()  # and the seeds differ


def test_benchmark_errors(tmp_path, capsys):
    assert main(["benchmark", "--env", "NoSuch-v0", "--out", str(tmp_path), "--quiet"]) == 2
    assert "unknown env id" in capsys.readouterr().err
    assert main(["benchmark", "--env", "RBCLinear-v0", "--agent", "nope", "--out", str(tmp_path), "--quiet"]) == 2


# ----------------------------------------------------------------------------- trained models
def _train_module():
    return load_script("baselines/train.py")


@pytest.fixture(scope="module")
def tiny_model(tmp_path_factory):
    pytest.importorskip("stable_baselines3")
    out = tmp_path_factory.mktemp("results") / "RBCLinear-v0" / "ppo-tiny"
    rec = _train_module().train("RBCLinear-v0", "ppo", timesteps=256, seed=1, num_envs=2, out=out, progress=False,
                                eval_episodes=2)
    return out, rec


def test_train_writes_results(tiny_model):
    out, rec = tiny_model
    for name in ("model.zip", "vecnormalize.pkl", "config.yaml", "curve.csv", "curve.png"):
        assert (out / name).is_file(), name
    import yaml

    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["env_id"] == "RBCLinear-v0" and cfg["algo"] == "ppo" and cfg["seed"] == 1
    assert cfg["package_version"] == flowenvs.__version__ and "git_commit" in cfg["provenance"]
    assert cfg["env_config"]["linear"] is True and cfg["timesteps"] == 256
    assert cfg["hyperparams"]["n_steps"] == 64 and cfg["evaluation"]["episodes"] == 2
    rows = list(csv.DictReader(open(out / "curve.csv")))
    assert rows and set(rows[0]) == {"timestep", "episode_return", "episode_length", "wall_s"}


def test_load_saved_model_by_path(tiny_model):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from flowenvs.controllers.sb3_agent import SB3Agent

    out, _ = tiny_model
    env = gym.make("RBCLinear-v0")
    a1 = SB3Agent.load(out, env=env)  # the folder
    a2 = make_agent(f"model:{out / 'model.zip'}", env)  # the zip, as `flowenvs run --agent model:PATH`
    obs, _ = env.reset(seed=0)
    act1, _ = a1.predict(obs)
    act2, _ = a2.predict(obs[None].repeat(3, axis=0))
    assert act1.shape == env.action_space.shape and act2.shape == (3,) + env.action_space.shape
    np.testing.assert_allclose(act2[0], act1, rtol=1e-5, atol=1e-7)  # float32 batch vs single
    # the same as the raw model on observations normalised by the saved statistics
    model = PPO.load(out / "model.zip", device="cpu")
    with open(out / "vecnormalize.pkl", "rb") as f:
        vn = pickle.load(f)
    assert isinstance(vn, VecNormalize)
    ref, _ = model.predict(vn.normalize_obs(obs), deterministic=True)
    np.testing.assert_allclose(act1, ref)
    with pytest.raises(ValueError, match="trained on observations"):
        SB3Agent.load(out, env=gym.make("RBCLinear-v0", nx=16, alpha_x=1.0, n_act=16, n_obs=16))
    with pytest.raises(FileNotFoundError):
        SB3Agent.load(out / "missing.zip")


def test_benchmark_runs_saved_models(tiny_model, tmp_path, capsys):
    out, _ = tiny_model
    results = out.parent.parent
    assert find_models(results, "RBCLinear-v0") == [out / "model.zip"]
    assert find_models(results, "RBCSuppress-v0") == []
    bench = tmp_path / "b"
    rc = main(["benchmark", "--env", "RBCLinear-v0", "--seeds", "1", "--agent", "zero", "--results", str(results),
               "--model", str(out), "--kw", "episode_time=0.01", "--out", str(bench), "--quiet", "--no-shipped"])
    assert rc == 0
    rec = json.loads((bench / "results.json").read_text())
    m = rec["envs"]["RBCLinear-v0"]["metrics"]
    assert list(m) == ["zero", "ppo:ppo-tiny"]  # found twice (folder and scan), run once
    assert "ppo:ppo-tiny" in capsys.readouterr().out
    # by default the models shipped with the package run too, with their training budget
    rc = main(["benchmark", "--env", "RBCLinear-v0", "--seeds", "1", "--agent", "zero", "--kw", "episode_time=0.01",
               "--out", str(bench), "--quiet"])
    rec = json.loads((bench / "results.json").read_text())
    shipped = [a for a in rec["envs"]["RBCLinear-v0"]["metrics"] if a.startswith("ars:ars-local-seed")]
    assert rc == 0 and shipped
    budget = rec["envs"]["RBCLinear-v0"]["budgets"][shipped[0]]
    assert budget["env_steps"] == budget["sb3_steps"] // 4 and budget["wall_s"] > 0  # 4 agents per plant step
    assert "train env steps" in (bench / "table.md").read_text()


def test_run_command_takes_a_model(tiny_model, tmp_path):
    out, _ = tiny_model
    rc = main(["run", "RBCLinear-v0", "--agent", "zero", "--agent", f"model:{out}", "--kw", "episode_time=0.01",
               "--out", str(tmp_path / "run"), "--quiet"])
    assert rc == 0 and (tmp_path / "run" / "table.md").is_file()


# ----------------------------------------------------------------------------- configs
@pytest.mark.parametrize("env_id", [e["id"] for e in ENV_TABLE])
def test_every_id_has_a_training_config(env_id):
    pytest.importorskip("yaml")
    train = _train_module()
    for algo in ("ppo", "sac", "td3"):
        cfg = train.load_config(env_id, algo)
        assert cfg["timesteps"] > 0 and cfg["num_envs"] >= 1 and cfg["hyperparams"]
        if algo == "ppo":
            hp = cfg["hyperparams"]
            rows = cfg["num_envs"]
            if cfg["multiagent"]:  # a shared policy: every agent of every member is a row
                from flowenvs.envs.multiagent import LocalView

                rows *= LocalView(gym.make(env_id, **cfg["env_kwargs"]).unwrapped.config, **cfg["multiagent"]).n_agents
            assert (hp["n_steps"] * rows) % hp["batch_size"] == 0


@pytest.mark.parametrize("name,algo", [("RBCSuppress-v0-ra15k", "ppo"), ("RBCSuppress-v0-ars9", "ars"),
                                       ("RBCSuppress-v0-ars9-long", "ars"), ("RBCSuppress-v0-ars9w3", "ars"),
                                       ("RBCSuppress-v0-ars9w3s", "ars"), ("RBCSuppress-v0-ars9w5s", "ars")])
def test_curriculum_configs_start_from_shipped_models_of_their_env(name, algo):
    """A curriculum stage's config, as its header's command reads it on a checkout: its
    ``init_from`` is a shipped model trained with the sensor planes of the stage's env, whose
    normalisation the stage keeps frozen, and the stage names the Ra it trains at."""
    pytest.importorskip("yaml")
    from flowenvs.benchmark_episodes import trained_sensor_heights

    train = _train_module()
    path = Path(__file__).resolve().parents[1] / "baselines" / "configs" / "curriculum" / f"{name}.yaml"
    cfg = train.load_config("RBCSuppress-v0", algo, path)
    src = Path(cfg["init_from"].replace("{seed}", "0"))
    assert (src / "model.zip").is_file() and (src / "config.yaml").is_file()
    assert cfg["env_kwargs"]["Ra"] > 1e4 and cfg["vecnormalize"]["training"] is False
    env = gym.make("RBCSuppress-v0", **{k: v for k, v in cfg["env_kwargs"].items() if k != "Ra"})
    assert trained_sensor_heights(src) == tuple(env.unwrapped.config.sensor_heights)


def test_shipped_specialists_of_another_ra_are_left_out():
    """A shipped learner whose training named an Ra (a curriculum stage) joins only benchmarks of
    envs at that Ra; learners trained at the id's default run at any Ra."""
    from types import SimpleNamespace

    from flowenvs.benchmark_episodes import ra_matches

    at = lambda ra: SimpleNamespace(unwrapped=SimpleNamespace(config=SimpleNamespace(Ra=ra)))  # noqa: E731
    assert ra_matches({"env_kwargs": {}}, at(1e4)) and ra_matches({}, at(3e4))
    assert not ra_matches({"env_kwargs": {"Ra": 1.5e4}}, at(1e4))
    assert ra_matches({"env_kwargs": {"Ra": 15000.0}}, at(1.5e4))
    assert ra_matches({"env_kwargs": {"Ra": 1.5e4}}, SimpleNamespace(config=SimpleNamespace()))  # a channel env


def test_budget_of_a_curriculum_counts_every_stage():
    from types import SimpleNamespace

    from flowenvs.benchmark_episodes import agent_budget

    first = {"timesteps": 100, "env_steps": 10, "wall_s": 1.5, "seed": 0}
    rec = {"timesteps": 300, "env_steps": 30, "wall_s": 2.0, "seed": 2,
           "init_from": {"timesteps": 200, "env_steps": None, "wall_s": 4.0, "init_from": first}}
    b = agent_budget(SimpleNamespace(config=rec))
    assert b == {"env_steps": 30 + 200 + 10, "sb3_steps": 600, "wall_s": 7.5, "seed": 2, "stages": 3}
    assert agent_budget(SimpleNamespace(config=first))["stages"] == 1
    assert agent_budget(SimpleNamespace(config={})) is None


def test_warm_start_continues_the_source_law(tiny_model, tmp_path):
    """``init_from``: the new run starts from the source's policy and normalisation (the same
    deterministic actions on the same raw observations before any update), records its source,
    and refuses a source that does not fit."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from flowenvs.envs.sb3 import make_sb3_vec_env

    train = _train_module()
    src, _ = tiny_model
    old = PPO.load(str(src / "model.zip"))
    with open(src / "vecnormalize.pkl", "rb") as fh:
        stats = pickle.load(fh)
    venv = VecNormalize(make_sb3_vec_env("RBCLinear-v0", num_envs=2))
    hp = train.build_hyperparams(train.load_config("RBCLinear-v0", "ppo")["hyperparams"], venv.action_space)
    hp.pop("policy")
    model = PPO("MlpPolicy", venv, seed=5, **hp)
    obs = np.random.default_rng(0).standard_normal((16,) + venv.observation_space.shape).astype(np.float32)
    before = model.predict(obs, deterministic=True)[0]
    rec = train.warm_start(model, venv, src, "ppo")
    want = old.predict(stats.normalize_obs(obs), deterministic=True)[0]
    got = model.predict(venv.normalize_obs(obs), deterministic=True)[0]
    np.testing.assert_array_equal(got, want)
    assert not np.allclose(before, want)  # a fresh policy acts otherwise: the copy did something
    np.testing.assert_array_equal(venv.obs_rms.var, stats.obs_rms.var)
    assert rec["path"] == str(src) and rec["timesteps"] == 256 and rec["seed"] == 1

    rec = train.warm_start(model, venv, src, "ppo", std=0.2)  # exploration restarted, the law kept
    np.testing.assert_allclose(np.exp(model.policy.log_std.detach().numpy()), 0.2, rtol=1e-6)
    np.testing.assert_array_equal(model.predict(venv.normalize_obs(obs), deterministic=True)[0], want)
    assert rec["std"] == 0.2
    with pytest.raises(ValueError, match="positive std"):
        train.warm_start(model, venv, src, "ppo", std=0.0)
    with pytest.raises(ValueError, match="hidden layers"):  # ARS starts only from a linear PPO actor
        train.warm_start(model, venv, src, "ars")
    other = PPO("MlpPolicy", venv, seed=5, **{**hp, "policy_kwargs": {"net_arch": [8]}})
    with pytest.raises(ValueError, match="does not match"):
        train.warm_start(other, venv, src, "ppo")
    with pytest.raises(ValueError, match="has vecnormalize.pkl"):
        train.warm_start(PPO("MlpPolicy", venv.venv, seed=5, **hp), venv.venv, src, "ppo")
    with pytest.raises(FileNotFoundError, match="results folder"):
        train.warm_start(model, venv, tmp_path, "ppo")
    venv.close()

    import shutil

    import yaml

    shutil.copytree(src, tmp_path / "src-seed1")
    out = tmp_path / "continued"
    train.train("RBCLinear-v0", "ppo", timesteps=128, seed=1, num_envs=2, out=out, progress=False,
                eval_episodes=0, init_from=str(tmp_path / "src-seed{seed}"))
    assert yaml.safe_load((out / "config.yaml").read_text())["init_from"]["path"] == str(tmp_path / "src-seed1")


def test_shipping_names_the_shipped_sources_of_a_chain_not_this_machines_paths(tmp_path):
    import yaml

    from flowenvs.benchmark_episodes import SHIPPED_MODELS, shipped_name, source_folder

    ship = load_script("baselines/ship.py")
    models = tmp_path / "models"
    for name, data in (("A", b"law a"), ("B", b"law b")):
        (models / "Env-v0" / name).mkdir(parents=True)
        (models / "Env-v0" / name / "model.zip").write_bytes(data)
    run, other = tmp_path / "runs" / "a-seed0", tmp_path / "runs" / "c-seed0"
    for folder, data in ((run, b"law a"), (other, b"law c")):  # run: the folder A was shipped from
        folder.mkdir(parents=True)
        (folder / "model.zip").write_bytes(data)
    rec = {"init_from": {"path": str(run), "init_from": {"path": str(models / "Env-v0" / "B"),
                                                         "init_from": {"path": str(other), "init_from": None}}}}
    assert ship.portable_sources(rec, models) == 2
    assert rec["init_from"]["path"] == "Env-v0/A" and rec["init_from"]["init_from"]["path"] == "Env-v0/B"
    assert rec["init_from"]["init_from"]["init_from"]["path"] == str(other)  # not shipped: as trained
    assert ship.portable_sources(rec, models) == 0  # named so already
    assert shipped_name(run, models) is None and shipped_name(models / "Env-v0", models) is None

    # the shipped records name their shipped sources so, and each name is a shipped model
    named = 0
    for cfg in SHIPPED_MODELS.glob("*/*/config.yaml"):
        node = yaml.safe_load(cfg.read_text()).get("init_from")
        while isinstance(node, dict):
            path = str(node["path"])
            assert not path.startswith(str(SHIPPED_MODELS.parents[2])), f"{cfg}: {path}"
            if not Path(path).is_absolute():
                assert (source_folder(path) / "model.zip").is_file() and shipped_name(source_folder(path)) == path
                named += 1
            node = node.get("init_from")
    assert named > 0
    assert source_folder(tmp_path) == tmp_path and source_folder("Env-v0/A") == Path("Env-v0/A")


@pytest.mark.parametrize("algo", ["sac", "td3", "ars"])
def test_off_policy_configs_build_and_train(algo, tmp_path):
    pytest.importorskip("stable_baselines3")
    rec = _train_module().train("RBCLinear-v0", algo, timesteps=64, seed=0, num_envs=2, out=tmp_path,
                                progress=False, eval_episodes=0)
    assert rec["algo"] == algo and (tmp_path / "model.zip").is_file()
    if algo == "ars":  # its training curve: one row per candidate of every update
        lines = (tmp_path / "curve.csv").read_text().splitlines()[1:]
        n_delta = _train_module().load_config("RBCLinear-v0", "ars")["hyperparams"]["n_delta"]
        assert len(lines) >= 2 * n_delta and len(lines) % (2 * n_delta) == 0


def test_hyperparameters_from_the_command_line_replace_the_configs(tmp_path):
    """``--hp KEY=VALUE`` (YAML values): the run's algorithm gets them in place of the config's, and
    its record says so; a malformed item is refused."""
    pytest.importorskip("sb3_contrib")
    import yaml

    train = _train_module()
    out = tmp_path / "ars"
    assert train.main(["RBCLinear-v0", "--algo", "ars", "--timesteps", "64", "--num-envs", "2", "--out", str(out),
                       "--eval-episodes", "0", "--quiet", "--hp", "delta_std=0.01",
                       "--hp", "learning_rate={linear: [0.02, 0.002]}"]) == 0
    hp = yaml.safe_load((out / "config.yaml").read_text())["hyperparams"]
    assert hp["delta_std"] == 0.01 and hp["learning_rate"] == {"linear": [0.02, 0.002]}
    assert hp["n_delta"] == train.load_config("RBCLinear-v0", "ars")["hyperparams"]["n_delta"]
    with pytest.raises(SystemExit):
        train.main(["RBCLinear-v0", "--algo", "ars", "--hp", "delta_std"])


def test_ars_takes_linear_schedules_of_its_step_and_noise():
    """``learning_rate`` / ``delta_std`` as ``{linear: [start, end]}``: ARS's schedules run from
    start (progress remaining 1) to end (0), linearly; a malformed schedule is refused."""
    pytest.importorskip("sb3_contrib")
    from sb3_contrib import ARS

    from flowenvs.envs.sb3 import make_sb3_vec_env

    train = _train_module()
    venv = make_sb3_vec_env("RBCLinear-v0", num_envs=1)
    hp = train.build_hyperparams({"learning_rate": {"linear": [0.06, 0.006]}, "delta_std": {"linear": [0.05, 0.01]},
                                  "n_delta": 2}, venv.action_space)
    model = ARS("LinearPolicy", venv, seed=0, **hp)
    for remaining, lr, std in ((1.0, 0.06, 0.05), (0.5, 0.033, 0.03), (0.0, 0.006, 0.01)):
        assert model.lr_schedule(remaining) == pytest.approx(lr, rel=1e-12)
        assert model.delta_std_schedule(remaining) == pytest.approx(std, rel=1e-12)
    assert train.build_hyperparams({"learning_rate": 0.02}, venv.action_space)["learning_rate"] == 0.02
    for bad in ({"linear": [0.1]}, {"cosine": [0.1, 0.01]}, {"linear": [0.1, -0.01]}):
        with pytest.raises(ValueError, match="learning_rate"):
            train.build_hyperparams({"learning_rate": bad}, venv.action_space)
    venv.close()


def test_ars_common_starts_share_the_start_within_an_update(tmp_path):
    """``common_starts``: all 2 n_delta candidates of one ARS update reset to the same seed (so
    to the same initial states), and the next update to another; without it the starts differ
    from candidate to candidate."""
    pytest.importorskip("sb3_contrib")
    import yaml

    train = _train_module()
    raw = yaml.safe_load((ROOT / "baselines" / "configs" / "RBCLinear-v0.yaml").read_text())
    raw["ars"]["common_starts"] = True
    cfg_path = tmp_path / "RBCLinear-v0.yaml"
    cfg_path.write_text(yaml.safe_dump(raw))
    assert train.load_config("RBCLinear-v0", "ars", cfg_path)["common_starts"] is True
    with pytest.raises(ValueError, match="common_starts is for ARS"):
        bad = dict(raw, ppo={**raw["ppo"], "common_starts": True})
        (tmp_path / "bad.yaml").write_text(yaml.safe_dump(bad))
        train.load_config("RBCLinear-v0", "ppo", tmp_path / "bad.yaml")

    from flowenvs.envs.sb3 import make_sb3_vec_env

    starts = train._common_starts_wrapper(make_sb3_vec_env("RBCLinear-v0", num_envs=2), base=7)
    starts.hold(7)
    a, b = starts.reset(), starts.reset()
    starts.hold(8)
    c = starts.reset()
    starts.release()
    d = starts.reset()
    assert np.array_equal(a, b) and not np.allclose(a, c) and not np.allclose(d, a)

    log = []  # (held seed, first observation) of every explicit reset
    reset = type(starts).reset

    def spy(self):
        obs = reset(self)
        log.append((self.held, obs.copy()))
        return obs

    type(starts).reset = spy
    Algo = train._common_starts_ars(starts)
    model = Algo("LinearPolicy", starts, n_delta=2, n_top=1, zero_policy=True, seed=0)
    model.learn(total_timesteps=1)  # one update: 4 candidates
    model.learn(total_timesteps=1, reset_num_timesteps=False)  # and a second
    held = [h for h, _ in log if h is not None]
    assert held == [7] * 4 + [8] * 4, held  # every candidate's reset, the update's seed
    obs = [o for h, o in log if h is not None]
    assert all(np.array_equal(obs[0], o) for o in obs[1:4]) and all(np.array_equal(obs[4], o) for o in obs[5:])
    assert not np.allclose(obs[0], obs[4])


def test_tune_runs_trials_and_writes_the_best_section(tmp_path):
    pytest.importorskip("optuna")
    import subprocess
    import sys

    import yaml

    out = tmp_path / "tune"
    r = subprocess.run([sys.executable, str(ROOT / "baselines" / "tune.py"), "RBCLinear-v0", "--trials", "2",
                        "--timesteps", "128", "--eval-episodes", "1", "--out", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    best = yaml.safe_load((out / "best.yaml").read_text())["ppo"]
    assert {"learning_rate", "gamma", "n_steps", "policy_kwargs"} <= set(best)
    assert (out / "trial-0" / "model.zip").is_file() and (out / "trial-1" / "config.yaml").is_file()
    assert "best trial" in r.stdout


def test_a_diverged_channel_episode_reports_no_drag():
    """A member that blew up leaves finite but huge readings before the env flags it: its
    drag, powers and savings are n/a in the table, not averaged in."""
    from flowenvs.benchmark_episodes import episode_metrics

    series = {k: [[0.0, 1.0, 2.0, 3.0, 1e176]] for k in ("time", "drag", "p_input", "p_pump")}
    ep = {"series": series, "rewards": [[0.1, 0.1, 0.1, -1e4]], "diverged": [True]}
    m = episode_metrics(ep, 0, channel=True)
    assert m["diverged"] and m["return"] == pytest.approx(-1e4 + 0.3)
    assert all(math.isnan(m[k]) for k in ("mean_drag", "drag_reduction_pct", "p_input", "net_saving"))
    ep["diverged"] = [False]
    assert episode_metrics(ep, 0, channel=True)["mean_drag"] == pytest.approx((3.0 + 1e176) / 2)


def test_models_of_other_sensor_planes_are_told_apart(tmp_path):
    """``sensors_match``: a shipped three-plane learner belongs on the default env, not on one of
    nine planes; a record of nine planes not on the default; a record without sensor planes (the
    channel's) on its env; a law of a wider window only on lines of the points it was trained on."""
    from flowenvs.benchmark_episodes import SHIPPED_MODELS, sensors_match, trained_sensor_heights

    three = SHIPPED_MODELS / "RBCSuppress-v0" / "ppo-local-seed0"
    nine = tuple(round(0.1 * i, 1) for i in range(1, 10))
    default_env = gym.make("RBCSuppress-v0", nx=16, nz=17, n_act=8, n_obs=8)
    nine_env = gym.make("RBCSuppress-v0", nx=16, nz=17, n_act=8, n_obs=8, sensor_heights=nine)
    assert trained_sensor_heights(three) == (0.2, 0.5, 0.8)
    assert sensors_match(three, default_env) and not sensors_match(three, nine_env)
    rec = tmp_path / "nine"
    rec.mkdir()
    (rec / "config.yaml").write_text("env_id: RBCSuppress-v0\nenv_kwargs: {sensor_heights: [" + ", ".join(map(str, nine)) + "]}\n")
    assert trained_sensor_heights(rec / "model.zip") == nine
    assert sensors_match(rec, nine_env) and not sensors_match(rec, default_env)
    channel = SHIPPED_MODELS / "ChannelDrag-v0" / "ppo-local-seed0"  # no sensor planes; a window of 5
    assert trained_sensor_heights(channel) is None and sensors_match(channel, gym.make("ChannelDrag-v0"))
    # a law of a 5-point window reads its neighbours at the spacing of its 32 points, not of 8
    w5 = SHIPPED_MODELS / "RBCSuppress-v0" / "ars9w5s-ra775k-seed0"
    assert sensors_match(w5, gym.make("RBCSuppress-v0", nx=64, nz=17, sensor_heights=nine))
    assert not sensors_match(w5, nine_env) and sensors_match(SHIPPED_MODELS / "RBCSuppress-v0" / "ppo9-local-seed2", nine_env)


def test_a_linear_law_warm_starts_a_wider_window_as_itself(tmp_path):
    """``init_from`` across sensor windows: the shipped nine-plane ARS law (window 1) into an ARS run
    of window 3 acts as the source on the same readings at every point (its weights at the window's
    centre, zeros beside; the new points normalised as the centre), whatever the neighbours read;
    a narrower window or another history is refused."""
    import yaml
    from sb3_contrib import ARS
    from stable_baselines3.common.vec_env import VecNormalize

    from flowenvs.benchmark import SHIPPED_MODELS

    train = _train_module()
    src = SHIPPED_MODELS / "RBCSuppress-v0" / "ars9-ra525k-seed0"
    nine = tuple(round(0.1 * i, 1) for i in range(1, 10))
    kw = dict(nx=16, nz=17, n_act=8, n_obs=8, sensor_heights=nine)

    def run(window, history=1):
        ma = dict(window=window, history=history, local_weight=0.0)
        venv = VecNormalize(train._make_vec("RBCSuppress-v0", 1, kw, ma), norm_reward=False, training=False)
        model = ARS("LinearPolicy", venv, seed=0, device="cpu", policy_kwargs={"with_bias": True}, zero_policy=False)
        return ma, venv, model

    ma, venv, model = run(3)
    rec = train.warm_start(model, venv, src, "ars", multiagent=ma)
    assert rec["window"] == [1, 3] and venv.observation_space.shape == (9, 3)
    old = ARS.load(str(src / "model.zip"), device="cpu")
    with open(src / "vecnormalize.pkl", "rb") as fh:
        stats = pickle.load(fh)
    for w in range(3):  # every point of the window normalised as the source's own point
        np.testing.assert_array_equal(venv.obs_rms.var[:, w], stats.obs_rms.var[:, 0])
    obs = (2e-3 * np.random.default_rng(3).standard_normal((64, 9, 3))).astype(np.float32)
    want = old.predict(stats.normalize_obs(obs[:, :, 1:2]), deterministic=True)[0]
    got = model.predict(venv.normalize_obs(obs), deterministic=True)[0]
    inside = np.abs(want) < 1.0  # the readings the law acts on, unclipped
    assert inside.sum() > 16 and np.abs(want[inside]).max() > 0.1
    np.testing.assert_allclose(got, want, atol=1e-6)
    np.testing.assert_array_equal(model.weights.numpy()[:27].reshape(9, 3)[:, [0, 2]], 0.0)
    model.save(tmp_path / "model.zip")
    venv.save(str(tmp_path / "vecnormalize.pkl"))
    (tmp_path / "config.yaml").write_text(yaml.safe_dump({"algo": "ars", "multiagent": ma}))
    venv.close()
    for (window, history), source in (((1, 1), tmp_path), ((3, 2), src)):
        ma2, venv2, model2 = run(window, history)
        with pytest.raises(ValueError, match="observation shape"):
            train.warm_start(model2, venv2, source, "ars", multiagent=ma2)
        venv2.close()


def test_a_symmetric_window_starts_from_a_law_as_its_mirror_symmetric_part(tmp_path):
    """``init_from`` into a symmetric window (``multiagent: {symmetric: true}``: own reading, then the
    mean of each pair): the shipped window-3 law becomes its part symmetric about the agent, on the
    raw readings: a reading at one point of a pair moves the action by the mean of the source's two
    gains there, the own point's gain unchanged; readings mirrored about the agent act as the
    source's on their symmetric part (closed forms from the source's stencil, ``local_gains``);
    the window-1 law goes in as itself.  A wider source is refused."""
    from sb3_contrib import ARS
    from stable_baselines3.common.vec_env import VecNormalize

    from flowenvs.benchmark import SHIPPED_MODELS
    from flowenvs.controllers.sb3_agent import SB3Agent

    train = _train_module()
    root = SHIPPED_MODELS / "RBCSuppress-v0"
    nine = tuple(round(0.1 * i, 1) for i in range(1, 10))
    kw = dict(nx=16, nz=17, n_act=8, n_obs=8, sensor_heights=nine)
    env = gym.make("RBCSuppress-v0", Ra=6.5e4, initial_state="modes", **kw)

    def run(window, src):
        ma = dict(window=window, history=1, local_weight=0.0, symmetric=True)
        venv = VecNormalize(train._make_vec("RBCSuppress-v0", 1, kw, ma), norm_reward=False, training=False)
        model = ARS("LinearPolicy", venv, seed=0, device="cpu", policy_kwargs={"with_bias": True}, zero_policy=False)
        rec = train.warm_start(model, venv, src, "ars", multiagent=ma)
        out = tmp_path / f"w{window}-{src.name}"
        out.mkdir()
        model.save(out / "model.zip")
        venv.save(str(out / "vecnormalize.pkl"))
        (out / "config.yaml").write_text(yaml.safe_dump({"algo": "ars", "multiagent": ma, "env_kwargs": kw}))
        venv.close()
        return rec, SB3Agent.load(out, env=env)

    import yaml

    src = root / "ars9w3-ra65k-seed2"
    K = SB3Agent.load(src, env=env).local_gains(env)  # (9, 3): left, own, right
    assert np.abs(K[:, 0] - K[:, 2]).max() > 0.05 * np.abs(K).max()  # the source is not symmetric (8.5%)
    rec, agent = run(3, src)
    assert rec["window"] == [3, 3] and rec["symmetric"] == [False, True]
    assert agent.view.agent_obs_shape == (9, 2)
    Ks = agent.local_gains(env)
    np.testing.assert_allclose(Ks, 0.5 * (K + K[:, ::-1]), rtol=0, atol=1e-7 * np.abs(K).max())  # 3.5e-9 measured
    rec1, agent1 = run(5, root / "ars9-ra525k-seed0")  # window 1 into a symmetric window of 5: itself
    K1 = SB3Agent.load(root / "ars9-ra525k-seed0", env=env).local_gains(env)
    assert rec1["window"] == [1, 5]
    want = np.zeros((9, 5))
    want[:, 2] = K1
    np.testing.assert_allclose(agent1.local_gains(env), want, rtol=0, atol=1e-7 * np.abs(K1).max())
    with pytest.raises(ValueError, match="no wider"):
        run(1, src)
    env.close()


def test_ars_warm_started_from_a_linear_ppo_learner_acts_as_it_does():
    """``init_from`` a PPO source in an ARS run: the shipped nine-plane 2e4 learner (a linear actor,
    one law shared by the points) as ARS's linear policy with a bias gives the same deterministic
    actions on the same raw observations; without the bias it is refused."""
    from sb3_contrib import ARS
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from flowenvs.benchmark import SHIPPED_MODELS

    train = _train_module()
    src = SHIPPED_MODELS / "RBCSuppress-v0" / "ppo9-ra20k-seed2"
    nine = tuple(round(0.1 * i, 1) for i in range(1, 10))
    ma = dict(window=1, history=1, local_weight=0.0)
    kw = dict(nx=16, nz=17, n_act=8, n_obs=8, sensor_heights=nine)
    venv = VecNormalize(train._make_vec("RBCSuppress-v0", 1, kw, ma), norm_reward=False, training=False)
    # zero_policy=False: ARS's parameter vector is then a copy, not the policy's own memory
    model = ARS("LinearPolicy", venv, seed=0, device="cpu", policy_kwargs={"with_bias": True}, zero_policy=False)
    rec = train.warm_start(model, venv, src, "ars")
    assert rec["path"] == "RBCSuppress-v0/ppo9-ra20k-seed2"  # a shipped source is named so, not by its path
    old = PPO.load(str(src / "model.zip"), device="cpu")
    # ARS perturbs and updates its own vector of the parameters: it must be the loaded law's
    old_weights = old.policy.state_dict()["action_net.weight"].numpy().ravel()
    np.testing.assert_array_equal(model.weights.numpy()[:9], old_weights)
    assert np.abs(old_weights).max() > 0.1
    with open(src / "vecnormalize.pkl", "rb") as fh:
        stats = pickle.load(fh)
    obs = (0.005 * np.random.default_rng(1).standard_normal((64,) + venv.observation_space.shape)).astype(np.float32)
    want = old.predict(stats.normalize_obs(obs), deterministic=True)[0]
    got = model.predict(venv.normalize_obs(obs), deterministic=True)[0]
    inside = (np.abs(want) > 0.05) & (np.abs(want) < 1.0)  # readings the law acts on, unclipped
    assert inside.all(), np.abs(want).ravel()
    np.testing.assert_array_equal(got, want)  # the same float32 operations
    bare = ARS("LinearPolicy", venv, seed=0, device="cpu")
    with pytest.raises(ValueError, match="with_bias"):
        train.warm_start(bare, venv, src, "ars")
    venv.close()
