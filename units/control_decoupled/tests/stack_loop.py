"""The phase-B joint loop of the captured stack, linearised, with the drives'
position loop: why a law's joint gains hold or drift on the nominal plant, and how
many steps of delay they tolerate.

Around the held joint references the stack (chaser + arm + target, base free:
the bus is force-free in phase B and its attitude loop is far slower) is
``M q̈ = τ``, with ``M`` the base-eliminated joint-space mass matrix of the
nominal model at a pose, plus the rotors' reflected inertia on the diagonal
(nominal runs: the harmonic drives' ``J_r``; the gear springs, 24-220 Hz, are
stiff at the loop's frequencies). Per control step ``dt`` (zero-order hold):

* the law's torque ``−Kp q − Kd ṙ``: a constant diagonal (decoupled law, its
  joint inertias times its gains) or ``Ĥ`` times the gains (combined law); ``ṙ``
  the encoders' rate, the one-step count difference through their first-order
  low-pass (``rate_tau_s``, exact discretisation as units/encoders; 0 for the
  ideal navigation's true rate), delayed by ``extra_steps`` more steps;
* the drives' PID on the motor angle (units/joint_motors, ``position_loop``):
  ``−kp_d q − kd_d q̇ + ki_d ∫(−q)``, on the true angle and rate (the drive's
  own encoder), never delayed.

The loop is stable when every eigenvalue of the transition matrix lies inside
the unit circle. Friction, quantisation and the current loop are left out.

``python -m proxops.units.control_decoupled.tests.stack_loop RUN_DIR`` prints
the spectral radius for the laws and gain pairs of the tuning procedure
(docs/campaigns.md) and the combined law's delay margin, at the pose of the
run's phase switch (``plant.q`` when ``guidance.phase`` first reaches 2) with
the sc2-leo scenario's values; ``... stack_loop --rigid K`` runs the combined
law's rigid closed loop with K extra steps of delay in phase B, the time-domain
check of that margin.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np


def loop_matrix(M, Kp, Kd, dt, rate_tau_s, drive=(0.0, 0.0, 0.0), extra_steps=0):
    """Transition matrix on x_k = [q_k, v_k, q_{k−1}, f_{k−1}, I_k, u_{k−1}..u_{k−n}]
    (each block 7 long: joint angle, rate, previous angle, filtered rate, the
    drives' integral of −q, the law's delayed commands)."""
    M, Kp, Kd = (np.asarray(a, dtype=float) for a in (M, Kp, Kd))
    n, d = M.shape[0], int(extra_steps)
    kp_d, kd_d, ki_d = drive
    Minv = np.linalg.inv(M)
    beta = 1.0 - np.exp(-dt / rate_tau_s) if rate_tau_s > 0.0 else None

    def advance(x):
        q, v, q_prev, f_prev, integral = (x[i * n:(i + 1) * n] for i in range(5))
        f = v if beta is None else f_prev + beta * ((q - q_prev) / dt - f_prev)
        history = np.concatenate((-Kp @ q - Kd @ f, x[5 * n:]))   # u_k, u_{k−1}, .., u_{k−d}
        tau = history[d * n:(d + 1) * n] - kp_d * q - kd_d * v + ki_d * integral
        a = Minv @ tau
        return np.concatenate((q + dt * v + 0.5 * dt * dt * a, v + dt * a, q, f,
                               integral - dt * q, history[:d * n]))

    return np.column_stack([advance(e) for e in np.eye((5 + d) * n)])


def spectral_radius(M, Kp, Kd, dt, rate_tau_s, drive=(0.0, 0.0, 0.0), extra_steps=0) -> float:
    """Largest eigenvalue modulus, leaving out the drives' integrators when the
    drives have no integral (then they are decoupled eigenvalues at exactly 1)."""
    A = loop_matrix(M, Kp, Kd, dt, rate_tau_s, drive, extra_steps)
    n = np.asarray(M).shape[0]
    if drive[2] == 0.0:
        keep = np.r_[0:4 * n, 5 * n:A.shape[0]]
        A = A[np.ix_(keep, keep)]
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def delay_margin_steps(M, Kp, Kd, dt, rate_tau_s, drive=(0.0, 0.0, 0.0), max_steps=64) -> int:
    """Largest number of extra steps of delay on the law's command with a stable
    loop (−1: unstable without). Counting up: delay only takes phase away from a
    PD loop, so the first unstable count ends it."""
    for k in range(max_steps + 1):
        if spectral_radius(M, Kp, Kd, dt, rate_tau_s, drive, k) >= 1.0:
            return k - 1
    return max_steps


def stack_mass_matrix(name: str, q_rad) -> np.ndarray:
    """The nominal model's base-eliminated joint-space mass matrix of the stack
    (target at the ideal grasp pose) at joint angles q_rad, the scenario's values."""
    from proxops.units.common.arm_model import grasp_pose_in_E
    from proxops.units.common.nominal import NominalModel
    from proxops.units.common.tests.scenario_data import controller_config, loop_case

    cfg, case = controller_config(name), loop_case(name)
    model = NominalModel(cfg.chaser, cfg.target, *grasp_pose_in_E(cfg.target))
    H = model.mass_matrix(model.configuration(case.r_C_O0, case.q_O_C0, np.asarray(q_rad, float)))
    return H[6:, 6:] - H[6:, :6] @ np.linalg.solve(H[:6, :6], H[:6, 6:])


def pose_at_phase_b(run_dir: Path) -> np.ndarray:
    from proxops.contract.runlog import load_signals

    signals = load_signals(Path(run_dir) / "run.mcap")
    t_phase, phase = signals["guidance"]["t"], signals["guidance"]["phase"]
    if not np.any(phase >= 2):
        raise SystemExit(f"{run_dir}: guidance.phase never reaches 2 (no phase B in this run)")
    t_b = t_phase[np.argmax(phase >= 2)]
    t, q = signals["plant"]["t"], signals["plant"]["q"]
    return q[min(np.searchsorted(t, t_b), len(t) - 1)]


def _table(run_dir: Path) -> None:
    from proxops.units.common.tests.scenario_data import _composed, instance_values

    composed = _composed("sc2")
    motors = composed["instance"]["motors"]["parameters"]
    drive = (motors["kp_pos_Nm_rad"], motors["kd_pos_Nm_s_rad"], motors["ki_pos_Nm_rad_s"])
    rate_tau_s = composed["instance"]["encoders"]["parameters"]["rate_filter_tau_s"]
    dt = composed["instance"]["control"]["step"]
    J_r = _rotor_inertia(composed)
    q_b = pose_at_phase_b(run_dir)
    M = stack_mass_matrix("sc2", q_b)
    tuning = instance_values("sc2", "control")
    replacement = composed["instance"]["control"]["replacement_tuning"]["control_decoupled"]
    J_B = np.asarray(replacement["joint_inertia_B"])
    cases = {"nominal (drives, encoders)": (M + J_r * np.eye(7), rate_tau_s, drive, dt),
             "-ideal (ideal joints, true rate)": (M, 0.0, (0.0, 0.0, 0.0), dt),
             "law's test (ideal joints, 50 Hz)": (M, 0.0, (0.0, 0.0, 0.0), 0.02)}
    print(f"pose at the phase switch q = {np.array2string(q_b, precision=4)} rad")
    print(f"stack mass matrix eigenvalues {np.array2string(np.linalg.eigvalsh(M), precision=3)} kg m2")
    laws = [("combined, Table 9", M @ np.diag(tuning["kp_joint_B"]), M @ np.diag(tuning["kd_joint_B"]))]
    for kp, kd in ((1, 4), (0.3, 0.6), (0.1, 0.6), (0.1, 0.3), (1, 0.3), (2, 0.3), (5, 0.3), (10, 0.3),
                   (20, 0.3)):
        laws.append((f"decoupled ({kp}, {kd})", np.diag(kp * J_B), np.diag(kd * J_B)))
    print("spectral radius per step (< 1: stable)")
    print(" | ".join(["law"] + list(cases)))
    for label, Kp, Kd in laws:
        cells = []
        for M_case, tau, drv, step in cases.values():
            cells.append(f"{spectral_radius(M_case, Kp, Kd, step, tau, drv):.6f}")
        print(" | ".join([label] + cells))
    print("delay margin, extra steps of delay on the law's command (nominal case)")
    M_nom, tau, drv, step = cases["nominal (drives, encoders)"]
    for label, Kp, Kd in laws[:1] + [row for row in laws if row[0] == "decoupled (2, 0.3)"]:
        print(f"{label}: {delay_margin_steps(M_nom, Kp, Kd, step, tau, drv)}; without the drives' loop "
              f"{delay_margin_steps(M_nom, Kp, Kd, step, tau)}; ideal joints, no rotors "
              f"(units/control/README.md's per-joint model) {delay_margin_steps(M, Kp, Kd, step, tau)}")


def _rotor_inertia(composed) -> float:
    """The drives' reflected rotor inertia N² J_motor (kg m²) of the nominal plant:
    the scenario's gear ratio, the plant's motor-shaft inertia (one value, all joints)."""
    from proxops.units.plant.variables import _parameters

    plant = composed["instance"]["plant"]["parameters"]
    J_motor = plant.get("J_motor") or next(v.start for v in _parameters() if v.name == "J_motor")
    N = composed["system"]["drives"]["gear_ratio"]
    assert len(set(J_motor)) == 1, J_motor
    return N * N * J_motor[0]


def rigid_loop_with_delay(extra_steps: int, dt_s: float = 0.01):
    """The combined law (SC2, Table 9 in phase B) on the rigid loop
    (units/control/rigid_loop.py: its own model as plant, true state, the
    command of step k acting over step k+1), its commands delayed by
    ``extra_steps`` more steps from the phase switch on: (phase-B joint errors,
    t_B), or the exception a diverging loop ends in."""
    from proxops.units.common.tests.scenario_data import controller_config, guidance_config, loop_case
    from proxops.units.control.rigid_loop import PythonLaw, run_loop

    class Delayed(PythonLaw):
        def __init__(self, config):
            super().__init__(config)
            self.pending = []

        def step(self, t_s, dt, est, refs):
            cmd = super().step(t_s, dt, est, refs)
            if refs["phase"] < 2:
                self.pending = [cmd] * extra_steps
                return cmd
            self.pending.append(cmd)
            return self.pending.pop(0)

    guidance = guidance_config("sc2")
    t_b = guidance.t_grasp_s + guidance.capture_duration_s
    _, _, log = run_loop(Delayed(controller_config("sc2")), loop_case("sc2"), dt_s=dt_s,
                         t_end_s=t_b + 60.0, guidance=guidance)
    t, joint_err = log[:, 0], log[:, 3]
    return joint_err[t > t_b], t_b


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--rigid":
        try:
            err, _ = rigid_loop_with_delay(int(sys.argv[2]))
            print(f"{sys.argv[2]} extra steps: phase-B joint error max {err.max():.2e} rad, "
                  f"60 s after the switch {err[-1]:.2e} rad")
        except (ValueError, ArithmeticError) as exc:     # the plant's state turns NaN
            print(f"{sys.argv[2]} extra steps: diverged ({exc})")
    elif len(sys.argv) == 2:
        _table(Path(sys.argv[1]))
    else:
        raise SystemExit("usage: python -m proxops.units.control_decoupled.tests.stack_loop RUN_DIR"
                         " | --rigid EXTRA_STEPS")
