"""Every analytic Jacobian of the navigation filters against central finite
differences of the nonlinear functions they linearise."""
import numpy as np
import pytest

from proxops.units.common import quaternion as quat
from proxops.units.common.frames import q_O_H
from proxops.units.navigation.error_state import attitude_residual, taylor_transition
from proxops.units.navigation.ge_filter import GEConfig, GEFilter, GEState, compose_fk_measurement, fk_jacobian
from proxops.units.navigation.model import Navigation
from proxops.units.navigation.tests.scenario_params import nav_parameters
from proxops.units.navigation.tc_filter import RATE_EULER, TCConfig, TCFilter, TCState

EPS = 1e-6
DEG = np.pi / 180


def numeric_jacobian(f, n_in, eps=EPS):
    cols = [(f(np.eye(n_in)[i] * eps) - f(-np.eye(n_in)[i] * eps)) / (2 * eps) for i in range(n_in)]
    return np.column_stack(cols)


def tc_plus(x: TCState, d):
    return TCState(x.r_CT_H + d[0:3], x.v_CT_H + d[3:6], quat.mul(x.q_C_T, quat.from_rotvec(d[6:9])),
                   x.w_TI_T + d[9:12])


def tc_minus(a: TCState, b: TCState):
    return np.concatenate((a.r_CT_H - b.r_CT_H, a.v_CT_H - b.v_CT_H,
                           attitude_residual(b.q_C_T, a.q_C_T), a.w_TI_T - b.w_TI_T))


def ge_plus(x: GEState, d):
    return GEState(x.r_GE_E + d[0:3], x.v_GE_E + d[3:6], quat.mul(x.q_E_G, quat.from_rotvec(d[6:9])),
                   x.w_GE_G + d[9:12])


@pytest.fixture
def rng():
    return np.random.default_rng(42)


@pytest.fixture
def tc(rng):
    p = nav_parameters()
    cfg = TCConfig(mean_motion_rad_s=1.1e-3, rate_model=RATE_EULER, I_T=np.diag([30.0, 45.0, 35.0]),
                   r_S_C=p.cs_r_S_B, q_C_S=p.cs_q_B_S, r_F_T=p.cs_r_F_T, q_T_F=p.cs_q_T_F)
    x = TCState(rng.normal(0, 2, 3), rng.normal(0, 0.01, 3), quat.normalize(rng.normal(size=4)),
                np.array([0.3, 2.5, -0.4]) * DEG)
    return TCFilter(cfg, x), x


def test_tc_measurement_jacobian(tc, rng):
    filt, x = tc
    q_C_H = quat.normalize(rng.normal(size=4))
    r0, q0 = filt.predicted_measurement(x, q_C_H)

    def h(d):
        r, q = filt.predicted_measurement(tc_plus(x, d), q_C_H)
        return np.concatenate((r - r0, attitude_residual(q0, q)))
    assert np.allclose(filt.measurement_jacobian(x, q_C_H), numeric_jacobian(h, 12), atol=1e-6)


def test_tc_transition_matrix(tc, rng):
    filt, x = tc
    dt, a_H, w_C = 0.1, rng.normal(0, 1e-3, 3), np.array([0.01, -0.02, 0.005])
    x1 = filt.propagate_state(x, dt, a_H, w_C)

    def f(d):
        return tc_minus(filt.propagate_state(tc_plus(x, d), dt, a_H, w_C), x1)
    F = taylor_transition(filt._jacobian(x), dt)
    assert np.allclose(F, numeric_jacobian(f, 12), atol=2e-6)


def test_ge_camera_jacobian(rng):
    p = nav_parameters()
    ge = GEFilter(GEConfig(r_G_T=p.r_G_T, q_T_G=p.q_T_G, r_S_E=p.as_r_S_B, q_E_S=p.as_q_B_S,
                           r_F_T=np.asarray(p.r_G_T) + [0.0, 0.03, 0.02], q_T_F=p.q_T_G))
    x = GEState(rng.normal(0, 0.3, 3), rng.normal(0, 0.01, 3), quat.normalize(rng.normal(size=4)),
                rng.normal(0, 0.02, 3))
    r0, q0 = ge.predicted_camera(x)

    def h(d):
        r, q = ge.predicted_camera(ge_plus(x, d))
        return np.concatenate((r - r0, attitude_residual(q0, q)))
    assert np.allclose(ge.camera_jacobian(x), numeric_jacobian(h, 12), atol=1e-6)


def test_fk_pseudo_measurement_jacobian(rng):
    p = nav_parameters()
    cfg = GEConfig(r_G_T=p.r_G_T, q_T_G=p.q_T_G)
    arm = dict(r_E_C=rng.normal(0, 1, 3), q_C_E=quat.normalize(rng.normal(size=4)),
               v_EC_C=rng.normal(0, 0.05, 3), w_EC_E=rng.normal(0, 0.05, 3))
    r_T_C, q_C_T = rng.normal(0, 2, 3), quat.normalize(rng.normal(size=4))
    v_TC_C, w_TC_T = rng.normal(0, 0.01, 3), np.array([0.2, 2.5, -0.3]) * DEG

    def z(d):
        m = compose_fk_measurement(cfg, **arm, r_T_C=r_T_C + d[0:3],
                                   q_C_T=quat.mul(q_C_T, quat.from_rotvec(d[6:9])),
                                   v_TC_C=v_TC_C + d[3:6], w_TC_T=w_TC_T + d[9:12], P_TC_C=np.eye(12))
        return m.state
    z0 = z(np.zeros(12))

    def diff(d):
        s = z(d)
        return np.concatenate((s.r_GE_E - z0.r_GE_E, s.v_GE_E - z0.v_GE_E,
                               attitude_residual(z0.q_E_G, s.q_E_G), s.w_GE_G - z0.w_GE_G))
    w_EC_C = quat.rotate(arm["q_C_E"], arm["w_EC_E"])
    J = fk_jacobian(cfg, q_C_E=arm["q_C_E"], q_C_T=q_C_T, w_TC_T=w_TC_T, w_EC_C=w_EC_C)
    assert np.allclose(J, numeric_jacobian(diff, 12), atol=1e-6)


def test_tc_state_reexpressed_in_C(rng):
    """The map of the T/C covariance to [r_T_C, v_TC_C, dtheta, w_TC_T] (model)."""
    nav = Navigation(nav_parameters())
    x = TCState(rng.normal(0, 2, 3), rng.normal(0, 0.01, 3), quat.normalize(rng.normal(size=4)),
                np.array([0.1, 2.5, 0.2]) * DEG)
    q_O_C, w_CI_C = quat.normalize(rng.normal(size=4)), np.array([0.01, -0.002, 0.003])

    def c_form(d):
        nav.tc.x = tc_plus(x, d)
        nav.tc.kf.P = np.eye(12)
        return nav._tc_in_C(q_O_C, w_CI_C, 0.0)
    base = c_form(np.zeros(12))

    def diff(d):
        r, q, v, w, _ = c_form(d)
        return np.concatenate((r - base[0], v - base[2], attitude_residual(base[1], q), w - base[3]))
    M_num = numeric_jacobian(diff, 12)
    P_C = base[4]  # = M I M'
    assert np.allclose(P_C, M_num @ M_num.T, atol=1e-6)
