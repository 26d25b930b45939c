"""The linearised phase-B stack loop (stack_loop.py): against the combined law's
per-joint delay-margin model (units/control/delay_margin.py, written separately)
where the two overlap, against Routh's condition for one joint under a PID drive
and a PD law, and its reading of the SC2 gains."""
import numpy as np
import pytest

from proxops.units.control import delay_margin as per_joint
from proxops.units.control_decoupled.tests import stack_loop


@pytest.mark.parametrize("extra", [0, 2, 5])
def test_a_diagonal_stack_without_drives_is_the_per_joint_model(extra):
    kp = np.array([0.46, 0.47, 0.59, 0.68, 1.06, 0.54, 0.91])
    kd = np.array([12.69, 12.8, 16.21, 18.75, 28.6, 14.7, 24.78])
    J = np.array([46.2, 65.4, 59.2, 119.2, 48.0, 42.0, 44.9])
    M = np.diag(J)
    rho = stack_loop.spectral_radius(M, np.diag(J * kp), np.diag(J * kd), 0.01, 0.02, extra_steps=extra)
    expected = max(per_joint.spectral_radius(p, d, 0.01, 0.02, extra) for p, d in zip(kp, kd))
    assert rho == pytest.approx(expected, rel=1e-9)


def test_the_delay_margin_of_a_diagonal_stack_is_its_weakest_joint():
    kp = np.array([0.46, 1.06, 0.91])
    kd = np.array([12.69, 28.6, 24.78])
    J = np.array([46.2, 48.0, 44.9])
    n = stack_loop.delay_margin_steps(np.diag(J), np.diag(J * kp), np.diag(J * kd), 0.01, 0.02)
    assert n == min(per_joint.delay_margin_steps(p, d, 0.01, 0.02) for p, d in zip(kp, kd))


@pytest.mark.parametrize("factor, stable", [(0.8, False), (1.25, True)])
def test_one_joint_under_the_drives_integral_follows_routh(factor, stable):
    # J s^3 + D s^2 + K s + ki: stable iff K D > J ki (D = law's + drive's rate
    # gain, K = law's + drive's stiffness). A fine step and the true rate make
    # the discrete loop the continuous one.
    J, kp_d, kd_d, ki_d, D_law = 100.0, 100.0, 15.0, 100.0, 30.0
    D = D_law + kd_d
    K = factor * J * ki_d / D
    rho = stack_loop.spectral_radius([[J]], [[K - kp_d]], [[D_law]], 1e-3, 0.0, (kp_d, kd_d, ki_d))
    assert (rho < 1.0) == stable


def test_sc2_stack_reading_of_the_gains():
    """At SC2's start pose (stack at the ideal grasp), with the nominal drives and
    encoders: the decoupled law's former (0.1, 0.3) drifts under the drives'
    integral and holds without drives; along the tuning procedure's kp ladder at
    kd 0.3 the loop only gains margin; the combined law's Table 9 holds."""
    from proxops.units.common.tests.scenario_data import instance_values, loop_case

    M = stack_loop.stack_mass_matrix("sc2", loop_case("sc2").q0_rad)
    J_B = np.diag(M)            # the decoupled law's joint_inertia_B (4 digits in the scenario)
    drive = (100.0, 15.0, 100.0)
    M_nom = M + 0.214 * np.eye(7)

    def rho(kp, kd, drv=drive, M_case=M_nom, tau=0.02):
        return stack_loop.spectral_radius(M_case, np.diag(kp * J_B), np.diag(kd * J_B), 0.01, tau, drv)

    assert rho(0.1, 0.3) > 1.0
    assert rho(0.1, 0.3, (0.0, 0.0, 0.0), M, 0.0) < 1.0
    ladder = [rho(kp, 0.3) for kp in (0.1, 1.0, 2.0, 5.0, 10.0, 20.0)]
    assert all(a > b for a, b in zip(ladder, ladder[1:])), ladder
    t = instance_values("sc2", "control")
    combined = stack_loop.spectral_radius(M_nom, M @ np.diag(t["kp_joint_B"]), M @ np.diag(t["kd_joint_B"]),
                                          0.01, 0.02, drive)
    assert combined < 1.0


@pytest.mark.slow  # two 80 s rigid closed loops at 100 Hz: ~60 s
def test_the_rigid_loop_holds_the_linearised_margin_and_diverges_beyond_it():
    """The combined law's phase B on its rigid loop (its own model as plant, true
    rate, one step of delay of its own): the law cancels the mass matrix, so the
    linearised margin (true rate) does not depend on the pose. With that margin
    of delay in all (its own step and margin − 1 more) the loop settles; two
    steps beyond (radius 1.019 per step) it diverges."""
    from proxops.units.common.tests.scenario_data import instance_values

    t = instance_values("sc2", "control")
    kp, kd = np.diag(t["kp_joint_B"]), np.diag(t["kd_joint_B"])
    margin = stack_loop.delay_margin_steps(np.eye(7), kp, kd, 0.01, 0.0)
    held, _ = stack_loop.rigid_loop_with_delay(margin - 1)
    assert held[-1] < 1e-3
    with pytest.raises((ValueError, ArithmeticError)):
        stack_loop.rigid_loop_with_delay(margin + 1)
