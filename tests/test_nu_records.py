"""The statistics of the Nu validation and convergence scripts (scripts/rbc_nu_validation.py,
scripts/rbc_nu_convergence.py) on records whose answers are known in closed form."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from repo_scripts import load_script
from seeded_states import theta_noise

val = load_script("scripts/rbc_nu_validation.py")


def record(t, nu, **extra):
    return dict(t=list(map(float, t)), nu=list(map(float, nu)), **extra)


def test_block_stats_mean_and_error_of_a_periodic_signal():
    # Nu = 4 + sin(2 pi t / 10) over 0..100: mean 4 exactly (whole periods), block means of
    # length 10 all 4, so their spread is round-off.
    t = np.linspace(0.0, 100.0, 10001)
    s = val.block_stats(t, 4.0 + np.sin(2 * np.pi * t / 10.0), 0.0, 100.0, 10.0)
    assert s["mean"] == pytest.approx(4.0, abs=1e-12)
    assert s["n_blocks"] == 10
    assert s["sem"] < 1e-3
    # blocks of 5 (half periods) alternate 4 +- 2/pi: their std is 2/pi (ddof 1 over 20)
    s5 = val.block_stats(t, 4.0 + np.sin(2 * np.pi * t / 10.0), 0.0, 100.0, 5.0)
    assert s5["block_std"] == pytest.approx(2 / np.pi * math.sqrt(20 / 19), rel=2e-3)


def test_pointwise_departure_of_two_records():
    t = np.linspace(0.0, 40.0, 401)
    a = 5.0 + 0.0 * t
    b = a + 1e-4 * np.exp(t / 4.0)  # 1% of 5 (0.05) reached at t = 4 ln 500 = 24.86
    pw = val.pointwise(record(t, b), record(t, a), marks=(5.0, 15.0, 25.0, 60.0))
    assert set(pw["max_abs"]) == {5.0, 15.0, 25.0}  # 60 lies beyond the records
    assert pw["max_abs"][15.0] == pytest.approx(1e-4 * math.exp(15 / 4), rel=1e-12)
    assert pw["first_departure"] == pytest.approx(4 * math.log(500), abs=0.1)
    same = val.pointwise(record(t, a), record(t, a))
    assert same["first_departure"] is None and same["max_abs"][25.0] == 0.0
    assert "none" in val.pointwise_text(same)


def test_convergence_table_reads_a_pr_row(tmp_path):
    conv = load_script("scripts/rbc_nu_convergence.py")
    t = np.arange(0.0, 30.0 + 1e-9, 0.1)
    tails = dict(fourier=1e-6, chebyshev=1e-7)
    name = val.case_name(1e6, 0.71)
    base = record(t, 8.0 + 0.1 * np.sin(t), nx=512, nz=97, dt=5e-7, tails_end=tails)
    fine = record(t, 8.0 + 0.1 * np.sin(t) + 0.04, nx=768, nz=145, dt=5e-7, tails_end=tails)
    (tmp_path / f"{name}_flowenvs.json").write_text(json.dumps(base))
    (tmp_path / f"{name}_fine768x145_flowenvs.json").write_text(json.dumps(fine))
    rows = conv.table(tmp_path, tmp_path / "none", skip=0.0, block=10.0)
    (row,) = rows
    assert (row["Ra"], row["Pr"], row["fine_grid"]) == (1e6, 0.71, [768, 145])
    assert row["diff"] == pytest.approx(-0.04 / 8.04, rel=2e-3)  # the offset, less the sine's 1e-3 share
    assert row["ok"]  # 0.5% < 1%
    assert row["pointwise"]["max_abs"][5.0] == pytest.approx(0.04, rel=1e-9)
    assert row["pointwise"]["first_departure"] is None
    assert "Pr 0.71" in (tmp_path / "convergence_table.md").read_text()
    assert (tmp_path / "convergence_nu.png").stat().st_size > 10_000  # the figure of the pair


def test_run_case_resumes_bit_for_bit(tmp_path, monkeypatch):
    """A run_case record stopped part-way (a killed job) and resumed from its checkpoint ends on
    exactly the record of an uninterrupted run: the checkpoint holds the multistep history."""
    from flowenvs.physics.rbc import RBCPlant

    p = val.preset_params(5e4, 7.0, 32, 17, 5e-5)
    plant = RBCPlant(p)
    plant.reset(theta_noise(plant, 1e-2, seed=0))
    plant.step(None, 20)
    start = tmp_path / "start.npz"
    val.export_start(plant, start, dict(Ra=5e4, Pr=7.0, nx=32, nz=17, dt=5e-5, source="test"))
    quiet = dict(log=lambda s: None, ckpt_every=0.0, start_npz=start, nx=32, nz=17, dt=5e-5)
    ref = val.run_case(5e4, 7.0, 2.0, 0.05, tmp_path / "a", **quiet)
    real, calls = RBCPlant.step, []

    def stop_at(self, *a, **k):
        calls.append(1)
        if len(calls) == 17:
            raise KeyboardInterrupt
        return real(self, *a, **k)

    monkeypatch.setattr(RBCPlant, "step", stop_at)
    with pytest.raises(KeyboardInterrupt):
        val.run_case(5e4, 7.0, 2.0, 0.05, tmp_path / "b", **quiet)
    monkeypatch.setattr(RBCPlant, "step", real)
    with np.load(tmp_path / "b" / "ra5e+04_pr7_flowenvs_ckpt.npz") as z:
        assert len(z["t"]) == 17 and any(k.startswith("stepper/") for k in z.files)
    got = val.run_case(5e4, 7.0, 2.0, 0.05, tmp_path / "b", resume=True, **quiet)
    assert len(got["t"]) == len(ref["t"]) > 17
    assert got["nu"] == ref["nu"] and got["ke"] == ref["ke"] and got["cfl_max"] == ref["cfl_max"]
    assert abs(ref["nu"][-1] - ref["nu"][0]) > 1e-6  # the record moves: the comparison means something
