"""What the navigation keeps between calls to save work gives what it would compute afresh."""
import copy

import numpy as np
import pytest
from scipy.linalg import expm

from proxops.units.common import quaternion as quat
from proxops.units.common.frames import q_O_H
from proxops.units.navigation.error_state import ConstantTransition, taylor_transition
from proxops.units.navigation.model import Navigation
from proxops.units.navigation.tc_filter import cw_matrix_H
from proxops.units.navigation.tests.scenario_params import nav_parameters

N_LEO = 1.1e-3  # rad/s


def test_constant_transition_is_the_series_and_the_held_input_integral():
    A = cw_matrix_H(N_LEO)
    cw = ConstantTransition(A, slice(3, 6))
    for dt in (0.01, 0.1, -0.25, 0.01):   # a dt again: from the cache
        Phi, Gamma = cw(dt)
        np.testing.assert_array_equal(Phi, taylor_transition(A, dt))
        # independent oracles: the matrix exponential, and the integral of
        # exp(A s) B over the step (trapezoidal on a fine grid)
        np.testing.assert_allclose(Phi, expm(A * dt), rtol=0, atol=1e-12)
        s = np.linspace(0.0, dt, 2001)
        integral = np.trapezoid([expm(A * si)[:, 3:6] for si in s], s, axis=0)
        np.testing.assert_allclose(Gamma, integral, rtol=0, atol=abs(dt) ** 3 * 1e-3)
    with pytest.raises(ValueError):
        cw(0.01)[0][0, 0] = 2.0   # shared: read-only


def test_constant_transition_keeps_the_sign_of_a_zero_step():
    A = cw_matrix_H(N_LEO)
    cw = ConstantTransition(A, slice(3, 6))
    for dt in (0.0, -0.0, 0.0):
        Phi, Gamma = cw(dt)
        ref = (np.eye(6) * dt + A * (0.5 * dt * dt))[:, 3:6]
        assert Gamma.tobytes() == ref.tobytes()   # -0.0 entries stay -0.0
        assert Phi.tobytes() == taylor_transition(A, dt).tobytes()


def test_constant_transition_bounded_and_copied_with_the_filter_state():
    cw = ConstantTransition(cw_matrix_H(N_LEO), slice(3, 6), cached=4)
    for k in range(1, 20):
        cw(-0.01 * k)   # camera latencies: a new dt every frame
    assert len(cw._cache) <= 4
    twin = copy.deepcopy(cw)
    np.testing.assert_array_equal(twin(0.01)[0], cw(0.01)[0])


def test_q_O_C_follows_a_new_attitude_and_a_new_time():
    nav = Navigation(nav_parameters())
    nav.att.q_I_C = quat.normalize([0.9, 0.1, -0.2, 0.3])

    def fresh(t):
        return quat.normalize(quat.mul(quat.conj(nav.orbit.q_I_O(t)), nav.att.q_I_C))

    first = nav.q_O_C(10.0)
    assert first.tobytes() == fresh(10.0).tobytes()
    assert nav.q_O_C(10.0) is first   # kept
    assert nav.q_O_C(10.01).tobytes() == fresh(10.01).tobytes()
    nav.att.q_I_C = quat.propagate(nav.att.q_I_C, np.array([0.01, 0.0, 0.02]), 0.1)
    moved = nav.q_O_C(10.01)
    assert moved.tobytes() == fresh(10.01).tobytes()
    assert quat.angle_between(moved, first) > 1e-4
    # the q_C_H kept with it follows too
    for q_O_C in (first, moved):
        assert nav._q_C_H(q_O_C).tobytes() == quat.mul(quat.conj(q_O_C), q_O_H).tobytes()
