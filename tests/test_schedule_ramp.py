"""The gain-scheduled route to high Ra (scripts/rbc_schedule_ramp.py, issue 10): conduction
brought back from the rolls at Ra 1e4 is held by the scheduled LQG through Ra steps, while
the design of the first Ra, not switched, loses it once Ra is well above that design's."""

from __future__ import annotations

import numpy as np
import pytest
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


@pytest.mark.parametrize("argv", [["--ra", "2e4,1e4"], ["--ra", "1e4"], ["--ra", "1e4,x"], ["--grid", "64"],
                                  ["--stage-time", "0"]])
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
