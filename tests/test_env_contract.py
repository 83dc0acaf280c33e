"""The Gymnasium API contract, once for every id of the registry (flowenvs.registration.ENV_TABLE).

What every env must keep, whatever its plant: the registry entry and its vector entry
point, spaces and the types of reset/step, gymnasium's check_env (small and default
grids), seeded reproducibility, pickling, the vector env equal to N single envs
(gymnasium's own SyncVectorEnv) through autoresets, rejected bad actions and arguments,
the end of an episode (ResetNeeded) and rendering.  The physics and the env-specific
behaviour (defaults, divergence criteria, clipping, rewards) stay in test_envs_rbc.py,
test_envs_channel.py and test_envs_linear.py.  Small grids keep the file fast (about 7 s on 2 cores).
"""

from __future__ import annotations

import dataclasses
import importlib
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import flowenvs  # noqa: F401  (registers the ids)
from flowenvs.registration import ENV_TABLE, register_envs

IDS = [e["id"] for e in ENV_TABLE]
# small grids per id (every registered id needs an entry here)
SMALL = {
    "RBCSuppress-v0": dict(nx=16, nz=17, n_act=8, n_obs=8),
    "RBCSuppress3D-v0": dict(nx=8, nz=13, n_act=8, n_obs=8),
    "RBCLinear-v0": dict(nx=8, alpha_x=1.0, nz=13, n_act=8, n_obs=8),
    "ChannelDrag-v0": dict(nx=8, ny=17, n_act=8, n_obs=8, dt=0.02, control_interval=2),
    "ChannelDrag3D-v0": dict(nx=4, nz=4, ny=13, n_act=4, n_obs=4, dt=0.02, control_interval=2),
    "ChannelLinear-v0": dict(nx=8, ny=17, n_act=8, n_obs=8, dt=0.02, control_interval=2),
    # the grid is that of the stored turbulent states (16 x 65 x 16): only the sensors,
    # actuators and the env step shrink
    "ChannelTurbulent-v0": dict(n_act=4, n_obs=4, control_interval=2),
}
# kwargs for a start that depends on the seed (the channel's default laminar start does not)
PERTURBED = dict(initial_state="perturbed", init_amplitude=0.02)
RANDOM_START = {
    "RBCSuppress-v0": {},  # rolls at a random phase, plus noise
    "RBCSuppress3D-v0": {},
    "RBCLinear-v0": {},  # random growing eigenmodes
    "ChannelDrag-v0": PERTURBED,
    "ChannelDrag3D-v0": PERTURBED,
    "ChannelLinear-v0": PERTURBED,
    "ChannelTurbulent-v0": {},  # a stored snapshot, shifted and reflected at random
}
# the second integration scheme of the vector-equals-sync check (the default is sbdf2)
SCHEMES = [(i, "sbdf2") for i in IDS] + [
    ("RBCSuppress-v0", "cnab2"), ("RBCSuppress-v0", "ars443"),
    ("ChannelDrag-v0", "cnab2"), ("ChannelDrag-v0", "ars443"),
]


def _load(entry_point: str):
    module, name = entry_point.split(":")
    return getattr(importlib.import_module(module), name)


ENTRY = {e["id"]: e for e in ENV_TABLE}
SINGLE = {i: _load(e["entry_point"]) for i, e in ENTRY.items()}
VECTOR = {i: _load(e["vector_entry_point"]) for i, e in ENTRY.items()}


def small_env(env_id, **kw):
    return SINGLE[env_id](**{**SMALL[env_id], **kw})


def random_actions(space, n, seed, scale=1.2):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-scale, scale, space.shape).astype(np.float32) for _ in range(n)]


def control_dt(env_id) -> float:
    return small_env(env_id).config.control_dt


def assert_same(x, y, what):
    """Equal to round-off: float64 to 1e-9, float32 (observations) to one unit in the last
    place.  A batched plant and single plants do the same arithmetic in different BLAS
    blockings, so their doubles differ at 1e-15; cast to float32, a value that falls on a
    rounding boundary can then differ by one ulp (seen in the turbulent channel)."""
    x, y = np.asarray(x), np.asarray(y)
    assert x.shape == y.shape and x.dtype == y.dtype, what
    if x.dtype == np.float32:
        np.testing.assert_array_max_ulp(x, y, maxulp=1)
    elif x.dtype.kind in "fc":
        np.testing.assert_allclose(x, y, rtol=1e-9, atol=1e-12, err_msg=what)
    else:
        np.testing.assert_array_equal(x, y, err_msg=what)


def assert_same_infos(a, b, what):
    assert sorted(a) == sorted(b), what
    for k in a:
        assert_same(a[k], b[k], f"{what}: info[{k!r}]")


def assert_infos_equal(a: dict, b: dict):
    assert sorted(a) == sorted(b)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)  # NaN == NaN here


# ----------------------------------------------------------------------------- registry
def test_registry_table():
    assert register_envs() == IDS  # idempotent, in table order
    assert set(SMALL) == set(IDS) == set(RANDOM_START), "add small test kwargs for every registered id"
    for env_id in IDS:
        spec = gym.spec(env_id)
        assert spec.entry_point == ENTRY[env_id]["entry_point"]
        assert spec.vector_entry_point == ENTRY[env_id]["vector_entry_point"] is not None
        assert spec.max_episode_steps is None  # episodes end inside the envs


@pytest.mark.parametrize("env_id", IDS)
def test_make_uses_entry_point(env_id):
    env = gym.make(env_id, **SMALL[env_id])
    assert type(env.unwrapped) is SINGLE[env_id]
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_make_vec_uses_vector_entry_point(env_id):
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", **SMALL[env_id])
    assert isinstance(envs, VECTOR[env_id])
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert envs.plant.batch == 2
    assert envs.observation_space.shape == (2,) + envs.single_observation_space.shape
    assert envs.action_space.shape == (2,) + envs.single_action_space.shape


# ----------------------------------------------------------------------------- spaces and types
@pytest.mark.parametrize("env_id", IDS)
def test_spaces_and_reset_step_types(env_id):
    env = small_env(env_id)
    A, O = env.action_space, env.observation_space
    assert isinstance(A, gym.spaces.Box) and A.dtype == np.float32
    assert np.all(A.low == -1.0) and np.all(A.high == 1.0)
    assert isinstance(O, gym.spaces.Box) and O.dtype == np.float32 and np.all(np.isfinite(O.high))
    out = env.reset(seed=0)
    assert isinstance(out, tuple) and len(out) == 2
    obs, info = out
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float32 and obs.shape == O.shape and obs in O
    assert isinstance(info, dict) and isinstance(info["diverged"], bool) and not info["diverged"]
    for a in random_actions(A, 2, 0, scale=1.0):
        out = env.step(a)
        assert isinstance(out, tuple) and len(out) == 5
        obs, r, term, trunc, step_info = out
        assert isinstance(obs, np.ndarray) and obs.dtype == np.float32 and obs in O
        assert type(r) is float and np.isfinite(r)
        assert type(term) is bool and type(trunc) is bool and not term and not trunc
        assert sorted(step_info) == sorted(info)  # the same keys at reset and step
        assert isinstance(step_info["clipped"], int)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_vector_reset_step_types(env_id):
    n = 3
    vec = VECTOR[env_id](num_envs=n, **SMALL[env_id])
    assert vec.num_envs == n
    assert vec.single_action_space == small_env(env_id).action_space
    assert vec.single_observation_space == small_env(env_id).observation_space
    obs, info = vec.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == (n,) + vec.single_observation_space.shape
    obs, r, term, trunc, step_info = vec.step(np.zeros(vec.action_space.shape, np.float32))
    assert obs.dtype == np.float32 and obs.shape == (n,) + vec.single_observation_space.shape
    assert r.shape == (n,) and r.dtype == np.float64 and np.isfinite(r).all()
    assert term.shape == trunc.shape == (n,) and term.dtype == trunc.dtype == np.bool_
    assert sorted(step_info) == sorted(info)
    for k, v in step_info.items():
        assert np.asarray(v).shape == (n,), k
    vec.close()


# ----------------------------------------------------------------------------- check_env
@pytest.mark.parametrize("small", [True, False], ids=["small", "default"])
@pytest.mark.parametrize("env_id", IDS)
def test_check_env(env_id, small):
    env = gym.make(env_id, **(SMALL[env_id] if small else {}))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.close()


# ----------------------------------------------------------------------------- determinism
def rollout(env, seed, actions):
    obs, info = env.reset(seed=seed)
    out = [(obs, 0.0, info)]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((obs, r, info))
        assert not term
    return out


@pytest.mark.parametrize("env_id", IDS)
def test_seeded_determinism(env_id):
    """The same seed and actions give the same episode (in a fresh env and after other
    episodes); another seed another start and episode."""
    env = small_env(env_id, **RANDOM_START[env_id])
    acts = random_actions(env.action_space, 4, 0)
    a = rollout(env, 5, acts)
    b = rollout(small_env(env_id, **RANDOM_START[env_id]), 5, acts)
    for (oa, ra, ia), (ob, rb, ib) in zip(a, b):
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb
        assert_infos_equal(ia, ib)
    c = rollout(env, 6, acts)
    assert not np.array_equal(a[0][0], c[0][0])
    assert not np.array_equal(a[-1][0], c[-1][0])
    d = rollout(env, 5, acts)  # the same env, back at seed 5
    for (oa, ra, ia), (od, rd, id_) in zip(a, d):
        np.testing.assert_array_equal(oa, od)
        assert ra == rd
        assert_infos_equal(ia, id_)


@pytest.mark.parametrize("env_id", IDS)
def test_pickle_round_trip(env_id):
    env = small_env(env_id, **RANDOM_START[env_id])
    acts = random_actions(env.action_space, 6, 1)
    env.reset(seed=3)
    for a in acts[:3]:
        env.step(a)
    clone = pickle.loads(pickle.dumps(env))
    for a in acts[3:]:
        o1, r1, t1, u1, i1 = env.step(a)
        o2, r2, t2, u2, i2 = clone.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert (r1, t1, u1) == (r2, t2, u2)
        assert_infos_equal(i1, i2)


# ----------------------------------------------------------------------------- vector == single
@pytest.mark.parametrize("env_id, scheme", SCHEMES)
def test_vector_env_equals_sync_vector_env(env_id, scheme):
    n = 3
    kw = dict(SMALL[env_id], scheme=scheme, episode_time=3 * control_dt(env_id), **RANDOM_START[env_id])
    vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    sync = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", **kw)
    assert isinstance(sync, SyncVectorEnv) and isinstance(vec, VECTOR[env_id])
    o1, i1 = vec.reset(seed=11)
    o2, i2 = sync.reset(seed=11)
    assert_same(o1, o2, "reset obs")
    assert_same_infos(i1, i2, "reset")
    acts = random_actions(vec.action_space, 9, 2)
    resets_seen = 0
    for k, a in enumerate(acts):
        if k == 2:  # put member 1 out of phase with the others
            mask = np.array([False, True, False])
            o1, i1 = vec.reset(options={"reset_mask": mask.copy()})
            o2, i2 = sync.reset(options={"reset_mask": mask.copy()})
            assert_same(o1, o2, "masked reset obs")
            assert_same_infos(i1, i2, "masked reset")
        r1 = vec.step(a)
        r2 = sync.step(a)
        for name, x, y in zip(("obs", "reward", "terminated", "truncated"), r1[:4], r2[:4]):
            assert_same(x, y, f"step {k}: {name}")
        assert_same_infos(r1[4], r2[4], f"step {k}")
        resets_seen += int(np.sum(r1[3]))
    assert resets_seen >= 4  # several truncations, hence autoresets, were compared


# ----------------------------------------------------------------------------- bad input
BAD_ACTIONS = [
    (lambda s: np.full(s, np.nan), "NaN"),
    (lambda s: np.where(np.arange(np.prod(s)).reshape(s) == 0, np.inf, 0.0), "infinite"),
    (lambda s: np.zeros(s[:-1] + (s[-1] + 1,)), "shape"),
    (lambda s: np.zeros(s[1:]), "shape"),
    (lambda s: np.zeros((1,) + s), "shape"),
    (lambda s: np.full(s, "a"), "real numbers"),
    (lambda s: np.zeros(s, dtype=complex), "real numbers"),
]


@pytest.mark.parametrize("bad", range(len(BAD_ACTIONS)), ids=["nan", "inf", "last+1", "first_axis_dropped", "batched", "str", "complex"])
@pytest.mark.parametrize("env_id", IDS)
def test_bad_actions(env_id, bad):
    make_action, match = BAD_ACTIONS[bad]
    env = small_env(env_id, **RANDOM_START[env_id])
    env.reset(seed=0)
    for _ in range(2):  # right after the reset, and with a multistep history
        before = pickle.dumps(env)
        with pytest.raises(ValueError, match=match):
            env.step(make_action(env.action_space.shape))
        assert pickle.dumps(env) == before  # nothing was stepped, drawn or counted
        env.step(np.zeros(env.action_space.shape))  # still usable


@pytest.mark.parametrize("env_id", IDS)
def test_bad_vector_action(env_id):
    vec = VECTOR[env_id](num_envs=2, **SMALL[env_id])
    vec.reset(seed=0)
    a = np.zeros(vec.action_space.shape)
    a[1].flat[3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        vec.step(a)
    with pytest.raises(ValueError, match="shape"):
        vec.step(a[0])
    vec.step(np.zeros(vec.action_space.shape))  # still usable


@pytest.mark.parametrize("env_id", IDS)
def test_unknown_and_invalid_kwargs_rejected(env_id):
    with pytest.raises(TypeError):
        gym.make(env_id, reynolds_number=100.0)
    with pytest.raises(ValueError, match="render_mode"):
        small_env(env_id, render_mode="human")
    with pytest.raises(ValueError, match="episode_time"):
        small_env(env_id, episode_time=0.0)


@pytest.mark.parametrize("env_id", IDS)
def test_reset_needed_and_options(env_id):
    env = small_env(env_id, episode_time=2 * control_dt(env_id))
    a = np.zeros(env.action_space.shape)
    with pytest.raises(ResetNeeded):
        env.step(a)
    env.reset(seed=0)
    assert not env.step(a)[3]
    assert env.step(a)[3]  # truncated after 2 steps
    with pytest.raises(ResetNeeded):
        env.step(a)
    # reset takes no options: not the first physical parameter (Ra, Re), nor anything else
    first = dataclasses.fields(env.config)[0].name
    for opts in ({first: 2 * getattr(env.config, first)}, {"bogus": 1}):
        with pytest.raises(ValueError, match="options"):
            env.reset(options=opts)
    env.reset(seed=0, options=None)
    env.reset(seed=0, options={})


# ----------------------------------------------------------------------------- render
@pytest.mark.parametrize("env_id", IDS)
def test_render(env_id):
    env = small_env(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    vec = VECTOR[env_id](num_envs=2, render_mode="rgb_array", **SMALL[env_id])
    vec.reset(seed=0)
    frames = vec.render()
    assert len(frames) == 2 and frames[0].shape == frame.shape
    with pytest.warns(UserWarning, match="render_mode"):
        assert small_env(env_id).render() is None  # no render_mode: nothing drawn, a warning
