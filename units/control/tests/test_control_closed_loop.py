"""Closed loop of the guidance and the combined law on the law's own model
(rigid_loop.py), with the one-step delay of co-simulation, at the contract's
50 Hz: phase A, capture, phase B."""
import numpy as np
import pytest

from proxops.units.common.tests.scenario_data import controller_config, guidance_config, loop_case
from proxops.units.control.rigid_loop import run_loop

# the scenarios' nominal bodies, starts, guidance and gains; SC2 with Table 9's
# phase-B rate gains (its scenario lowers kd_joint_B for the real encoders and
# drives, which this rigid loop on true states does not have)
SC1, SC2 = loop_case("sc1"), loop_case("sc2")
KD_JOINT_B_TABLE_9 = [12.69, 12.80, 16.21, 18.75, 28.60, 14.70, 24.78]


def _sc2_law():
    return controller_config("sc2", kd_joint_B=KD_JOINT_B_TABLE_9)


@pytest.mark.slow  # an 80 s closed loop: ~18 s
def test_sc2_captures_the_tumbling_target_and_stiffens_the_arm():
    cfg = guidance_config("sc2")
    t_b = cfg.t_grasp_s + cfg.capture_duration_s
    plant, (gd, ctl), log = run_loop(_sc2_law(), SC2, dt_s=0.02,
                                     t_end_s=t_b + 60.0, guidance=cfg)
    t, grasp_err, ref_err, joint_err = log.T
    at_grasp = np.searchsorted(t, cfg.t_grasp_s - 1e-9)
    assert grasp_err[0] == pytest.approx(0.3, abs=0.01)        # §2.4: 0.3 m to go
    assert grasp_err[at_grasp] < 0.01                           # on G within 1 cm at t_grasp
    assert ref_err[:at_grasp].max() < 0.01                      # tracking the guidance
    assert plant.captured
    # phase B: the target's 2.5 deg/s tumble was taken up, the joints settle
    assert joint_err[-1] < 1e-4                                 # << 1e-3 rad within 60 s
    assert np.linalg.norm(plant.base()[3]) < 1e-3               # stack rate damped (rad/s)
    # post-capture no force is commanded
    est = plant.estimates()
    refs = gd.step(t[-1], 0.02, est).as_ports()
    assert refs["phase"] == 2 and refs["grip"]
    cmd = ctl.step(t[-1], 0.02, est, refs)
    np.testing.assert_array_equal(cmd.F_cmd_C, 0.0)


@pytest.mark.slow  # SC1 is also run through the master (test_control_scenario.py)
def test_sc1_phase_a_grasps_within_one_centimetre():
    plant, ctl, log = run_loop(controller_config("sc1"), SC1, dt_s=0.05, t_end_s=75.0,
                               guidance=guidance_config("sc1"))
    assert log[0, 1] == pytest.approx(0.54, abs=0.01)          # §2.3: 0.54 m to go
    assert log[-1, 1] < 0.01


@pytest.mark.slow
def test_sc2_phase_b_step_hand_over_still_settles():
    """phase_b_blend_s = 0 is the paper's step: hold the joints at once."""
    cfg = guidance_config("sc2", phase_b_blend_s=0.0)
    t_b = cfg.t_grasp_s + cfg.capture_duration_s
    plant, _, log = run_loop(_sc2_law(), SC2, dt_s=0.02, t_end_s=t_b + 60.0,
                             guidance=cfg)
    t, _, _, joint_err = log.T
    assert joint_err[t > t_b].max() > 1e-3   # the step hand-over jolts the arm ...
    assert joint_err[-1] < 1e-3              # ... and it still settles within 60 s
