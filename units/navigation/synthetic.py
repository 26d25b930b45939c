"""Synthetic truth and measurements for exercising the navigation filters.

Independent of the filters' own discretisation on purpose: translation uses the
exact CW transition (scipy expm) at a fine step, the target's rotation is
Euler's equations integrated by classic RK4 at the fine step, and noise is
drawn per fine step as continuous white noise of the stated PSD. Used by the
unit tests (consistency, convergence, outages) and handy for tuning.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm

from proxops.units.common import quaternion as quat
from proxops.units.common.frames import R_H_O, R_O_H, q_O_H

from .tc_filter import cw_matrix_H


@dataclass
class RelativeTruthConfig:
    mean_motion_rad_s: float = 2 * np.pi / 6600.0
    I_T: np.ndarray = field(default_factory=lambda: np.diag([30.0, 45.0, 35.0]))
    r_CT_H0: np.ndarray = field(default_factory=lambda: R_H_O @ np.array([-2.5, 0.0, 0.0]))
    v_CT_H0: np.ndarray = field(default_factory=lambda: np.zeros(3))
    q_O_T0: np.ndarray = field(default_factory=lambda: quat.IDENTITY.copy())
    w_TI_T0: np.ndarray = field(default_factory=lambda: np.array([0.0, 2.5 * np.pi / 180, 0.0]))
    q_O_C: np.ndarray = field(default_factory=lambda: quat.from_axis_angle([1, 2, 3], 0.05))
    a_C_H: np.ndarray = field(default_factory=lambda: np.zeros(3))  # commanded, constant [m/s^2]
    sigma_acc: float = 1e-4  # white acceleration PSD sqrt [m/s^2/sqrt(Hz)]
    sigma_alpha: float = 1e-5  # white target angular acceleration PSD sqrt
    dt_fine_s: float = 0.01
    # a deterministic angular acceleration of the target from a time on (e.g. the
    # arm detumbling it after capture): (t_start_s, alpha_T [rad/s^2])
    alpha_from: tuple | None = None


@dataclass
class RelativeTruth:
    t: np.ndarray  # [s]
    r_CT_H: np.ndarray  # (N, 3)
    v_CT_H: np.ndarray
    q_C_T: np.ndarray  # (N, 4)
    w_TI_T: np.ndarray  # (N, 3)
    w_CI_C: np.ndarray  # (3,) constant: chaser holds its attitude in O
    q_C_H: np.ndarray  # (4,)
    cfg: RelativeTruthConfig


def _rk4(f, y, dt, arg):
    # classic RK4 at the fine step (|w| dt ~ 1e-3 rad): truth error << filter error
    k1 = f(0.0, y, arg)
    k2 = f(0.0, y + 0.5 * dt * k1, arg)
    k3 = f(0.0, y + 0.5 * dt * k2, arg)
    k4 = f(0.0, y + dt * k3, arg)
    return y + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def simulate_relative(cfg: RelativeTruthConfig, duration_s: float, rng: np.random.Generator,
                      ) -> RelativeTruth:
    n = cfg.mean_motion_rad_s
    dt = cfg.dt_fine_s
    steps = int(round(duration_s / dt))
    A = cw_matrix_H(n)
    aug = np.zeros((9, 9))
    aug[:6, :6] = A
    aug[3:6, 6:9] = np.eye(3)
    E = expm(aug * dt)
    Phi, Gamma = E[:6, :6], E[:6, 6:9]
    w_OI_O = np.array([0.0, -n, 0.0])
    q_C_O = quat.conj(cfg.q_O_C)
    w_CI_C = quat.rotate(q_C_O, w_OI_O)
    I_T, I_inv = np.asarray(cfg.I_T, float), np.linalg.inv(cfg.I_T)

    def rot_rhs(_t, y, torque_acc):
        q, w = y[:4], y[4:]
        w_TO_T = w - quat.rotate(quat.conj(q), w_OI_O)
        dq = quat.derivative(q, w_TO_T)
        dw = -I_inv @ np.cross(w, I_T @ w) + torque_acc
        return np.concatenate((dq, dw))

    rv = np.concatenate((cfg.r_CT_H0, cfg.v_CT_H0)).astype(float)
    y = np.concatenate((quat.normalize(cfg.q_O_T0), cfg.w_TI_T0)).astype(float)
    out_rv, out_y = [rv.copy()], [y.copy()]
    for k in range(steps):
        acc_noise = rng.normal(0.0, cfg.sigma_acc / np.sqrt(dt), 3)
        rv = Phi @ rv + Gamma @ (cfg.a_C_H + acc_noise)
        alpha = rng.normal(0.0, cfg.sigma_alpha / np.sqrt(dt), 3)
        if cfg.alpha_from is not None and k * dt >= cfg.alpha_from[0]:
            alpha = alpha + np.asarray(cfg.alpha_from[1], float)
        y = _rk4(rot_rhs, y, dt, alpha)
        y[:4] = quat.normalize(y[:4])
        out_rv.append(rv.copy())
        out_y.append(y.copy())
    rv_arr, y_arr = np.array(out_rv), np.array(out_y)
    q_C_T = np.array([quat.normalize(quat.mul(q_C_O, q)) for q in y_arr[:, :4]])
    return RelativeTruth(t=np.arange(steps + 1) * dt, r_CT_H=rv_arr[:, :3], v_CT_H=rv_arr[:, 3:],
                         q_C_T=q_C_T, w_TI_T=y_arr[:, 4:], w_CI_C=w_CI_C,
                         q_C_H=quat.mul(q_C_O, q_O_H), cfg=cfg)


def camera_measurement(truth: RelativeTruth, k: int, r_S_C, q_C_S, r_F_T, q_T_F,
                       sigma_r_S, sigma_att_F, rng: np.random.Generator):
    """Body-camera pose of F in S at fine index k, with Gaussian noise (Eq. 9 truth)."""
    R_C_H = quat.dcm(truth.q_C_H)
    q_S_C = quat.conj(q_C_S)
    r_T_C = -(R_C_H @ truth.r_CT_H[k])
    r_F_S = quat.rotate(q_S_C, r_T_C + quat.rotate(truth.q_C_T[k], r_F_T) - np.asarray(r_S_C))
    q_S_F = quat.mul(quat.mul(q_S_C, truth.q_C_T[k]), q_T_F)
    r_noisy = r_F_S + rng.normal(0.0, 1.0, 3) * np.asarray(sigma_r_S)
    q_noisy = quat.normalize(quat.mul(q_S_F, quat.from_rotvec(rng.normal(0.0, 1.0, 3)
                                                             * np.asarray(sigma_att_F))))
    return r_noisy, q_noisy


def r_CT_O(truth: RelativeTruth, k: int) -> np.ndarray:
    return R_O_H @ truth.r_CT_H[k]


# --- a whole scene: every input of the navigation unit, with its truth -----------

@dataclass
class SceneConfig:
    relative: RelativeTruthConfig = field(default_factory=lambda: RelativeTruthConfig(
        dt_fine_s=0.05, r_CT_H0=R_H_O @ np.array([-2.5, 0.0, 0.0])))
    q0_rad: np.ndarray = field(default_factory=lambda: np.array([0.0, -0.45, 0.0, 2.1, 0.0, -1.65, 0.0]))
    q_amp_rad: np.ndarray = field(default_factory=lambda: np.array([0.05, 0.03, 0.04, -0.05, 0.03, 0.04, 0.02]))
    q_freq_rad_s: float = 0.2
    gyro_bias: np.ndarray = field(default_factory=lambda: np.array([2e-5, -1e-5, 1.5e-5]))
    sigma_gyro_arw: float = 0.15 * np.pi / 180 / 60  # STIM300 ARW [rad/sqrt(s)]
    sigma_st_S: tuple = (1.45e-5, 1.45e-5, 1.36e-4)  # 3", 3", 28" (mount = C)
    gnss_time_tag: bool = True
    sigma_gnss_r: float = 3.0
    sigma_gnss_v: float = 0.05
    enc_counts_per_rev: int = 2 ** 17
    enc_bias_rad: np.ndarray = field(default_factory=lambda: np.array([3e-5, -2e-5, 4e-5, -5e-5, 1e-5, 2e-5, -3e-5]))
    cs_sigma_r_S: np.ndarray = field(default_factory=lambda: np.array([0.002, 0.002, 0.005]))
    cs_sigma_att: float = 0.2 * np.pi / 180
    as_sigma_r_S: np.ndarray = field(default_factory=lambda: np.array([0.001, 0.001, 0.002]))
    as_sigma_att: float = 0.2 * np.pi / 180
    cs_period_steps: int = 5  # body camera every 5 nav steps (2 Hz at 10 Hz)
    as_period_steps: int = 5
    cs_latency_steps: int = 1
    as_latency_steps: int = 1
    as_from_s: float = 10.0  # arm camera valid from this time on
    cs_from_s: float = 0.0  # body camera valid from this time on
    cs_outage_s: tuple = ()  # (start, end) of a body-camera outage
    gnss_period_steps: int = 10  # 1 Hz at 10 Hz
    report_sigmas: bool = False  # cameras output their sigmas (as units/camera does)
    phase_from_s: float | None = None  # the controller reports post-capture (2) from then on
    dt_nav_s: float = 0.1


def scene(p, cfg: SceneConfig, duration_s: float, seed: int):
    """Inputs (list of dicts, one per navigation step at t_k) and truth (list of
    dicts at t_k) for the navigation unit with parameters ``p`` (its geometry is
    taken as the true one). Chaser holding its attitude in O near r_C_O = -2.5 m
    x_O, target tumbling at the origin, arm joints oscillating; sensors with
    white noise (gyro with a constant bias), cameras with latency."""
    from proxops.units.common import arm_model
    from proxops.units.common.frames import CircularOrbit

    rng = np.random.default_rng(seed)
    rel = simulate_relative(cfg.relative, duration_s + 1.0, rng)
    orbit = CircularOrbit(p.orbit_radius_m, p.orbit_inclination_rad, p.orbit_raan_rad,
                          p.orbit_arg_latitude0_rad)
    arm = arm_model.Arm.kinematic(p.arm_lengths, p.arm_r_A0_C, p.arm_q_C_A0)
    q_O_C = quat.normalize(cfg.relative.q_O_C)
    R_O_C = quat.dcm(q_O_C)
    w_OI_O = orbit.w_OI_O()
    stride = int(round(cfg.dt_nav_s / cfg.relative.dt_fine_s))
    n_steps = int(round(duration_s / cfg.dt_nav_s))
    truths, inputs = [], []
    for k in range(n_steps + 1):
        i = k * stride
        t = k * cfg.dt_nav_s
        inputs.append(_scene_inputs(p, cfg, rel, orbit, arm, k, t, i, stride, q_O_C, w_OI_O, rng,
                                    seed))
        truths.append(_scene_truth(p, cfg, rel, arm, i, t, q_O_C, R_O_C, w_OI_O))
    return inputs, truths


def _joints(cfg: SceneConfig, t: float):
    w = cfg.q_freq_rad_s
    return cfg.q0_rad + cfg.q_amp_rad * np.sin(w * t), cfg.q_amp_rad * w * np.cos(w * t)


def _encoder(cfg: SceneConfig, q) -> np.ndarray:
    """As units/encoders: quantised to the count, plus a constant bias per joint."""
    delta = 2.0 * np.pi / cfg.enc_counts_per_rev
    return delta * np.round(np.asarray(q) / delta) + cfg.enc_bias_rad


def _scene_truth(p, cfg, rel, arm, i, t, q_O_C, R_O_C, w_OI_O):
    from proxops.units.common import arm_model

    r_C_O, v_C_O = R_O_H @ rel.r_CT_H[i], R_O_H @ rel.v_CT_H[i]
    q_O_T = quat.normalize(quat.mul(q_O_C, rel.q_C_T[i]))
    w_TO_T = rel.w_TI_T[i] - quat.rotate(quat.conj(q_O_T), w_OI_O)
    q, qd = _joints(cfg, t)
    r_G_T, q_T_G = np.asarray(p.r_G_T, float), np.asarray(p.q_T_G, float)
    R_O_T = quat.dcm(q_O_T)
    return dict(t=t, r_C_O=r_C_O, v_C_O=v_C_O, q_O_C=q_O_C,
                w_CO_C=rel.w_CI_C - R_O_C.T @ w_OI_O,
                r_T_O=np.zeros(3), v_T_O=np.zeros(3), q_O_T=q_O_T, w_TO_T=w_TO_T,
                r_G_O=R_O_T @ r_G_T, v_G_O=R_O_T @ np.cross(w_TO_T, r_G_T),
                q_O_G=quat.mul(q_O_T, q_T_G), w_GO_G=quat.rotate(quat.conj(q_T_G), w_TO_T),
                q=q, qd=qd, r_E_O=arm_model.end_effector_O(arm, r_C_O, q_O_C, q)[0])


def _camera_pose(r_B_O, q_O_B, r_S_B, q_B_S, r_T_O, q_O_T, r_F_T, q_T_F):
    q_O_S = quat.mul(q_O_B, q_B_S)
    r_S_O = r_B_O + quat.rotate(q_O_B, r_S_B)
    r_F_O = r_T_O + quat.rotate(q_O_T, r_F_T)
    return quat.rotate(quat.conj(q_O_S), r_F_O - r_S_O), quat.mul(quat.mul(quat.conj(q_O_S), q_O_T), q_T_F)


def _scene_inputs(p, cfg, rel, orbit, arm, k, t, i, stride, q_O_C, w_OI_O, rng, seed):
    from proxops.units.common import arm_model

    r_C_O, v_C_O = R_O_H @ rel.r_CT_H[i], R_O_H @ rel.v_CT_H[i]
    q_I_C = quat.mul(orbit.q_I_O(t), q_O_C)
    # GNSS: a fix every gnss_period_steps, held in between (no time tag, as the slot)
    k_fix = (k // cfg.gnss_period_steps) * cfg.gnss_period_steps
    i_fix = k_fix * stride
    r_C_I, v_C_I = orbit.to_I(k_fix * cfg.dt_nav_s, R_O_H @ rel.r_CT_H[i_fix], R_O_H @ rel.v_CT_H[i_fix])
    grng = np.random.default_rng([seed, 3, k_fix])
    q, qd = _joints(cfg, t)
    u = dict(
        w_meas_C=rel.w_CI_C + cfg.gyro_bias + rng.normal(0, cfg.sigma_gyro_arw / np.sqrt(cfg.dt_nav_s), 3),
        q_I_C_meas=quat.mul(q_I_C, quat.from_rotvec(rng.normal(0, 1, 3) * np.asarray(cfg.sigma_st_S))),
        st_valid=True, st_time=t,
        r_C_I_meas=r_C_I + grng.normal(0, cfg.sigma_gnss_r, 3),
        v_C_I_meas=v_C_I + grng.normal(0, cfg.sigma_gnss_v, 3), gnss_valid=True,
        gnss_time=k_fix * cfg.dt_nav_s if cfg.gnss_time_tag else -1.0,
        phase=int(cfg.phase_from_s is not None and t >= cfg.phase_from_s) * 2,
        q_meas=_encoder(cfg, q), qd_meas=(_encoder(cfg, q) - _encoder(cfg, _joints(cfg, t - cfg.dt_nav_s)[0]))
        / cfg.dt_nav_s if k > 0 else np.zeros(7),
        F_cmd_C=quat.rotate(quat.conj(q_O_C), R_O_H @ cfg.relative.a_C_H) * p.m_C_kg,
        cs_valid=False, cs_t_image=-1.0, cs_r_F_S=np.zeros(3), cs_q_S_F=quat.IDENTITY.copy(),
        as_valid=False, as_t_image=-1.0, as_r_F_S=np.zeros(3), as_q_S_F=quat.IDENTITY.copy(),
        cs_sigma_r_F_S=np.zeros(3), cs_sigma_att_S=np.zeros(3),
        as_sigma_r_F_S=np.zeros(3), as_sigma_att_S=np.zeros(3))
    # cameras: frames taken every period, delivered `latency` steps later
    for cam in ("cs", "as"):
        period, lat = getattr(cfg, f"{cam}_period_steps"), getattr(cfg, f"{cam}_latency_steps")
        k_img = ((k - lat) // period) * period
        t_first = cfg.as_from_s if cam == "as" else cfg.cs_from_s
        if k_img < 0 or k_img * cfg.dt_nav_s < t_first:
            continue
        if cam == "cs" and cfg.cs_outage_s and cfg.cs_outage_s[0] <= k_img * cfg.dt_nav_s < cfg.cs_outage_s[1]:
            continue
        j = k_img * stride
        t_img = k_img * cfg.dt_nav_s
        r_Ci, q_O_T = R_O_H @ rel.r_CT_H[j], quat.mul(q_O_C, rel.q_C_T[j])
        if cam == "cs":
            r_B_O, q_O_B = r_Ci, q_O_C
        else:
            qj, _ = _joints(cfg, t_img)
            r_B_O, q_O_B = arm_model.end_effector_O(arm, r_Ci, q_O_C, qj)
        rF, qF = _camera_pose(r_B_O, q_O_B, getattr(p, f"{cam}_r_S_B"), getattr(p, f"{cam}_q_B_S"),
                              np.zeros(3), q_O_T, getattr(p, f"{cam}_r_F_T"), getattr(p, f"{cam}_q_T_F"))
        sig_r = getattr(cfg, f"{cam}_sigma_r_S")
        sig_a = getattr(cfg, f"{cam}_sigma_att")
        # noise drawn from a per-frame generator so repeated deliveries are identical
        frng = np.random.default_rng([seed, {'cs': 1, 'as': 2}[cam], k_img])
        u[f"{cam}_valid"] = True
        u[f"{cam}_t_image"] = t_img
        u[f"{cam}_r_F_S"] = rF + frng.normal(0, 1, 3) * sig_r
        u[f"{cam}_q_S_F"] = quat.mul(qF, quat.from_rotvec(frng.normal(0, sig_a, 3)))
        if cfg.report_sigmas:  # the camera states its own 1-sigma (attitude: left, in S)
            u[f"{cam}_sigma_r_F_S"] = np.asarray(sig_r, float) * np.ones(3)
            u[f"{cam}_sigma_att_S"] = np.full(3, float(sig_a))
    return u
