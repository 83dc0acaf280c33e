"""The developed states shipped with the package (issue 10): the Ra 1e6 presets' starts, whose
spin-ups took 21 (Pr 7) and 56 minutes (Pr 0.71) here (scripts/ship_rbc_states.py writes
them).  That the lookup comes before the cache and refuses a file of other parameters is
tested in test_rbc_range.py."""

from __future__ import annotations

import json

import numpy as np
import pytest

import flowenvs.envs.rbc_states as envrbc_states
import flowenvs.physics.rbc as rbc
import flowenvs.physics.rbc_developed as rbcdev
from flowenvs.physics.rbc import RBCParams, RBCPlant


def _shipped_files():
    return sorted(rbcdev.SHIPPED_DIR.glob("rbc-developed-*.npz"))


def _spec_of(f):
    with np.load(f, allow_pickle=False) as z:
        return json.loads(str(z["meta"]))["spec"]


def _params_of(spec):
    return RBCParams(Ra=spec["Ra"], Pr=spec["Pr"], nx=spec["nx"], ny=spec["ny"], nz=spec["nz"], dt=spec["dt"],
                     alpha_x=spec["alpha_x"], alpha_y=spec["alpha_y"], scheme=spec["scheme"],
                     dealias=spec["dealias"])


def test_the_shipped_developed_states(monkeypatch):
    """The package ships the Ra 1e6 developed starts (Pr 7 and 0.71; spin-ups of 113 390 and
    356 035 steps): each file is under 1 MB, named by its spec's key, is what the env asks for
    (gym.make at that Ra and Pr finds it with no spin-up), is resolved by the tails measure,
    and its record ends on its own state (its Nu is the record's last value, the tails
    and the mean over the last third are those of the state and the record)."""
    from flowenvs.cache import cache_key
    from flowenvs.physics.rbc_presets import TAIL_MAX

    files = _shipped_files()
    got = {}
    monkeypatch.setattr(rbcdev, "_spin_up", lambda *a, **k: pytest.fail("spin-up of a shipped state"))
    for f in files:
        assert f.stat().st_size < 1 << 20
        spec = _spec_of(f)
        assert f.stem == cache_key("rbc-developed", spec) and spec["version"] == rbcdev.DEVELOPED_VERSION
        got[(spec["Ra"], spec["Pr"])] = f
        # what the env asks for at that Ra and Pr (its preset grid, step and spin-up)
        cfg = envrbc_states.env_config("RBCSuppress-v0", Ra=spec["Ra"], Pr=spec["Pr"])
        monkeypatch.setattr(rbcdev, "_DEVELOPED", {})
        st = envrbc_states.developed_start(cfg, progress=False)
        assert st.path == f
        assert json.loads(json.dumps(rbc._state_spec(st.params, st.t_spin, st.seed, 1e-3), default=float)) == spec
        plant = RBCPlant(st.params)
        plant.reset(st.X[None])
        assert float(plant.nusselt()[0].mean()) == pytest.approx(st.nusselt[-1], rel=1e-12, abs=0)
        assert st.t_spin - 1e-12 <= st.times[-1] < st.t_spin + st.params.dt  # t_spin in whole steps
        tail = st.times >= st.times[-1] * (2.0 / 3.0)
        assert st.nusselt_mean == pytest.approx(st.nusselt[tail].mean(), rel=1e-14)
        tails = rbc.spectral_tails(plant)
        assert tails == pytest.approx(st.tails, rel=1e-9) and max(tails.values()) < TAIL_MAX
    assert {(1e6, 7.0), (1e6, 0.71)} <= set(got)


@pytest.mark.parametrize("Pr", [7.0, 0.71])
def test_a_shipped_state_is_the_spinup_of_this_code(Pr):
    """The first half free-fall time of a shipped state's spin-up, run here from its seed,
    gives its record's first Nu (bit for bit on the machine that built it; to round-off on
    others): the file is this code's spin-up of these parameters (about 10 s each)."""
    f = next(f for f in _shipped_files() if _spec_of(f)["Pr"] == Pr)
    spec = _spec_of(f)
    with np.load(f, allow_pickle=False) as z:
        times, nus = z["times"], z["nusselt"]
    p = _params_of(spec)
    short = rbcdev._spin_up(p, float(times[1]), spec["seed"], spec["amplitude"], False)
    assert np.array_equal(short.times, times[:2])
    assert abs(nus[1] - 1.0) > 1e-8  # the seeded noise has moved Nu: the comparison means something
    assert short.nusselt[1] - 1.0 == pytest.approx(nus[1] - 1.0, rel=1e-8)


def test_ship_script_checks_and_ships(tmp_path, monkeypatch):
    """scripts/ship_rbc_states.py on a cheap preset (Ra 6e4, 192 x 33, a spin-up of seconds):
    it refuses an under-resolved state (tails) and a file over its size limit, and a state it
    ships is then the env's start with no spin-up."""
    import warnings

    import gymnasium as gym

    import flowenvs.envs.rbc_config as envrbc_config
    from repo_scripts import load_script

    monkeypatch.setenv("FLOWENVS_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(rbcdev, "_DEVELOPED", {})
    monkeypatch.setattr(envrbc_config, "_WARNED", set())
    ship_dir = tmp_path / "shipped"
    monkeypatch.setattr(rbcdev, "SHIPPED_DIR", ship_dir)
    script = load_script("scripts/ship_rbc_states.py")
    with pytest.raises(SystemExit, match="fail the resolution measure"):  # seeded noise still there
        script.ship("RBCSuppress-v0", dict(Ra=6e4, spinup_time=0.002), 1 << 20, log=lambda s: None)
    with pytest.raises(SystemExit, match="over the 1000 allowed"):
        script.ship("RBCSuppress-v0", dict(Ra=6e4), 1000, log=lambda s: None)
    assert not list(ship_dir.glob("*.npz"))
    f = script.ship("RBCSuppress-v0", dict(Ra=6e4), 1 << 20, log=lambda s: None)
    assert f.parent == ship_dir and f.stat().st_size < 1 << 20
    entry = tmp_path / "cache" / "v1" / f.name  # shipped under its cache entry's name
    assert entry.exists()
    entry.unlink()
    monkeypatch.setattr(rbcdev, "_DEVELOPED", {})
    monkeypatch.setattr(rbcdev, "_spin_up", lambda *a, **k: pytest.fail("spin-up although shipped"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = gym.make("RBCSuppress-v0", Ra=6e4)
    st = env.unwrapped._task.developed
    assert st.path == f and st.nusselt_mean > 3.0
    with np.load(f, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
    assert meta["shipped"]["cpu"] and meta["nusselt_mean"] == st.nusselt_mean
    assert script.list_shipped(out=lambda s: None) == [f]
