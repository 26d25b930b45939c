"""A small closed loop for law development and tests: the guidance (units/guidance)
and a control law driving a pinocchio forward-dynamics (ABA) model of chaser +
arm with true-state feedback.

This is *not* the project's plant (that is the C FMU, run through the master in
the scenario tests); it is the controller's own model used as a plant, which is
exactly the condition under which the computed-torque law must be perfect
(paper §3.3: asymptotic tracking with perfect knowledge of the parameters).
The target moves kinematically (constant body rate, no contact). The bodies
and the start come from the caller (:class:`LoopCase`: tests build it from a
scenario's ``[system]`` table).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from proxops.units.common import arm_model, quaternion as quat
from proxops.units.common.arm_model import ChaserBody, TargetBody
from proxops.units.common.gnc import Estimates
from proxops.units.control.controller import Controller, ControllerConfig, Reference
from proxops.units.guidance.model import Guidance, GuidanceConfig


@dataclass(frozen=True)
class LoopCase:
    """The loop's plant: chaser and target bodies and the start, in O."""

    chaser: ChaserBody
    target: TargetBody
    r_C_O0: np.ndarray
    q_O_C0: np.ndarray
    q0_rad: np.ndarray
    r_T_O0: np.ndarray
    q_O_T0: np.ndarray
    w_TO_T0: np.ndarray   # target rate relative to O, in T (constant until capture)


class PinocchioPlant:
    def __init__(self, scenario: LoopCase, dt_s: float = 0.01):
        self.scenario = scenario
        self.model = arm_model.build_model(scenario.chaser)
        self.model.gravity = pin.Motion.Zero()
        self.data = self.model.createData()
        self.ee_id = self.model.getFrameId("E")
        self.dt_s = dt_s
        self.x = arm_model.pin_configuration(scenario.r_C_O0, scenario.q_O_C0, scenario.q0_rad)
        self.v = np.zeros(self.model.nv)
        self.t_s = 0.0
        self.captured = False

    def capture(self) -> None:
        """Lock the target to link 7 where it is now (rigid, plastic impact).

        Post-capture velocities conserve momentum: H_stack v+ = H v- + J_Tᵀ (I_T V_T),
        with J_T the LOCAL Jacobian of the target frame in the stacked model and
        V_T the target's twist in T before capture.
        """
        sc = self.scenario
        r_T, q_O_T, w_T, _, _ = self.target()
        r_E, q_O_E = self.end_effector()
        q_E_O = quat.conj(q_O_E)
        stacked = arm_model.build_model(sc.chaser, sc.target, quat.rotate(q_E_O, r_T - r_E),
                                        quat.mul(q_E_O, q_O_T))
        stacked.gravity = pin.Motion.Zero()
        data = stacked.createData()
        H_free = pin.crba(self.model, self.data, self.x)
        H_free = np.triu(H_free) + np.triu(H_free, 1).T
        H_stack = pin.crba(stacked, data, self.x)
        H_stack = np.triu(H_stack) + np.triu(H_stack, 1).T
        t_id = stacked.getFrameId("T")
        J_T = pin.computeFrameJacobian(stacked, data, self.x, t_id, pin.LOCAL)
        V_T = np.concatenate((np.zeros(3), w_T))  # target centre at rest in O, spinning
        h_T = arm_model.target_inertia(sc.target).matrix() @ V_T
        self.v = np.linalg.solve(H_stack, H_free @ self.v + J_T.T @ h_T)
        self.model, self.data = stacked, data
        self.captured = True

    def _acc(self, x, v, tau):
        return pin.aba(self.model, self.data, x, v, tau)

    def advance(self, tau: np.ndarray, duration_s: float) -> None:
        """RK4 on the manifold (pinocchio integrate), constant generalised force."""
        n = max(1, int(round(duration_s / self.dt_s)))
        h = duration_s / n
        m = self.model
        for _ in range(n):
            x, v = self.x, self.v
            k1v, k1a = v, self._acc(x, v, tau)
            x2 = pin.integrate(m, x, 0.5 * h * k1v)
            k2v, k2a = v + 0.5 * h * k1a, None
            k2a = self._acc(x2, k2v, tau)
            x3 = pin.integrate(m, x, 0.5 * h * k2v)
            k3v = v + 0.5 * h * k2a
            k3a = self._acc(x3, k3v, tau)
            x4 = pin.integrate(m, x, h * k3v)
            k4v = v + h * k3a
            k4a = self._acc(x4, k4v, tau)
            self.x = pin.integrate(m, x, h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v))
            self.v = v + h / 6.0 * (k1a + 2 * k2a + 2 * k3a + k4a)
        self.t_s += duration_s

    # truth ------------------------------------------------------------------
    def base(self):
        r = self.x[:3].copy()
        q_O_C = quat.normalize(np.r_[self.x[6], self.x[3:6]])
        v_O = quat.rotate(q_O_C, self.v[:3])
        return r, v_O, q_O_C, self.v[3:6].copy()

    def joints(self):
        return self.x[7:].copy(), self.v[6:].copy()

    def end_effector(self):
        pin.framesForwardKinematics(self.model, self.data, self.x)
        oMe = self.data.oMf[self.ee_id]
        return oMe.translation.copy(), quat.from_dcm(oMe.rotation)

    def target(self):
        """Target pose and motion: constant body rate before capture, the
        stacked model's frames after."""
        sc = self.scenario
        if self.captured:
            pin.forwardKinematics(self.model, self.data, self.x, self.v)
            pin.updateFramePlacements(self.model, self.data)
            T = self.data.oMf[self.model.getFrameId("T")]
            G = self.data.oMf[self.model.getFrameId("G")]
            w_T = pin.getFrameVelocity(self.model, self.data, self.model.getFrameId("T"),
                                       pin.LOCAL).angular.copy()
            return (T.translation.copy(), quat.from_dcm(T.rotation), w_T,
                    G.translation.copy(), quat.from_dcm(G.rotation))
        w = np.asarray(sc.w_TO_T0, float)
        q_O_T = quat.propagate(sc.q_O_T0, w, self.t_s)
        r_T = np.asarray(sc.r_T_O0, float)
        r_G, q_G = arm_model.grasp_point_O(sc.target, r_T, q_O_T)
        return r_T, q_O_T, w, r_G, q_G

    def estimates(self) -> Estimates:
        r_C, v_C, q_C, w_C = self.base()
        r_T, q_T, w_T, r_G, q_G = self.target()
        q, qd = self.joints()
        w_T_O = quat.rotate(q_T, w_T)
        v_T = np.zeros(3)
        if self.captured:
            v_T = pin.getFrameVelocity(self.model, self.data, self.model.getFrameId("T"),
                                       pin.LOCAL_WORLD_ALIGNED).linear.copy()
        return Estimates.from_ports(dict(
            r_C_O_est=r_C, v_C_O_est=v_C, q_O_C_est=q_C, w_CO_C_est=w_C,
            r_T_O_est=r_T, v_T_O_est=v_T, q_O_T_est=q_T, w_TO_T_est=w_T,
            r_G_O_est=r_G, v_G_O_est=v_T + np.cross(w_T_O, r_G - r_T), q_O_G_est=q_G,
            w_GO_G_est=quat.rotate(quat.conj(q_G), w_T_O), q_est=q, qd_est=qd))


class PythonLaw:
    """:class:`Controller` with the loop's interface: ``initial(t, est, refs)`` /
    ``step(t, dt, est, refs)``, ``refs`` being the guidance's port values."""

    def __init__(self, config: ControllerConfig):
        self.controller = Controller(config)

    def initial(self, t_s, est, refs: dict):
        return self.controller.initial(t_s, est, Reference.from_ports(refs))

    def step(self, t_s, dt_s, est, refs: dict):
        return self.controller.step(t_s, dt_s, est, Reference.from_ports(refs))


def run_loop(law, scenario: LoopCase, dt_s: float, t_end_s: float, guidance):
    """Closed loop from 0 to t_end; returns the plant, the (guidance, law) pair
    and a log of (t, |r_E - r_G|, |r_E - r_E_ref|, |q - q_ref|) rows.

    ``law`` is a :class:`ControllerConfig` or an object with the
    :class:`PythonLaw` interface (e.g. :class:`FmuController`); ``guidance`` a
    :class:`GuidanceConfig` or a :class:`Guidance`. Every step the guidance runs first and the law reads its
    references of the same step (the order the scenarios use). The target is
    captured (locked to link 7) when the gripper command closes."""
    plant = PinocchioPlant(scenario)
    ctl = PythonLaw(law) if isinstance(law, ControllerConfig) else law
    gd = Guidance(guidance) if isinstance(guidance, GuidanceConfig) else guidance
    est = plant.estimates()
    refs = gd.initial(0.0, est).as_ports()
    cmd = ctl.initial(0.0, est, refs)
    log = []
    n = int(round(t_end_s / dt_s))
    for k in range(n):
        t = k * dt_s
        est = plant.estimates()
        tau = np.concatenate((cmd.F_cmd_C, cmd.M_cmd_C, cmd.tau_q_cmd))
        # commands computed at the previous step apply over [t, t + dt]:
        # the one-step delay of a co-simulation with the controller first
        refs_next = gd.step(t, dt_s, est).as_ports()
        cmd_next = ctl.step(t, dt_s, est, refs_next)
        if refs["grip"] and not plant.captured:
            plant.capture()
        plant.advance(tau, dt_s)
        cmd, refs = cmd_next, refs_next
        r_E, _ = plant.end_effector()
        r_G = plant.target()[3]
        q, _ = plant.joints()
        log.append((plant.t_s, np.linalg.norm(r_E - r_G), np.linalg.norm(r_E - refs["r_E_O_ref"]),
                    np.linalg.norm(q - refs["q_ref"])))
    return plant, (gd, ctl), np.array(log)


class FmuController:
    """Drives a control-law FMU (FMI 2.0 or 3.0 co-simulation, through FMPy) with
    the interface of :class:`PythonLaw`: ``initial(t, est, refs)`` /
    ``step(t, dt, est, refs)`` returning an object with the command attributes
    the loop reads. The guidance references it gets are set only where the FMU
    has the input (the contract's optional ones may be missing).

    Port names are the control slot's (docs/signals.md); vectors may be FMI 3.0
    arrays or FMI 2.0 structured names.
    """

    OUTPUTS = {"F_cmd_C": 3, "M_cmd_C": 3, "tau_q_cmd": 7, "tau_rw_cmd_C": 3, "tau_cmd_C": 3}

    def __init__(self, fmu_path, parameters: dict | None = None):
        import types

        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        from fmpy.fmi3 import FMU3Slave

        self._ns = types.SimpleNamespace
        self.md = read_model_description(str(fmu_path))
        self.dir = extract(str(fmu_path))
        self.fmi3 = self.md.fmiVersion.startswith("3")
        cls = FMU3Slave if self.fmi3 else FMU2Slave
        token = self.md.instantiationToken if self.fmi3 else self.md.guid
        self.fmu = cls(guid=token, unzipDirectory=self.dir,
                       modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="ctl")
        self.fmu.instantiate()
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.parameters = parameters or {}

    def _refs(self, name, n):
        if name in self.vars:
            return [self.vars[name].valueReference]
        return [self.vars[f"{name}[{i}]"].valueReference for i in range(1, n + 1)]

    def _set(self, name, values):
        values = np.atleast_1d(np.asarray(values, dtype=float)).tolist()
        vrs = self._refs(name, len(values))
        (self.fmu.setFloat64 if self.fmi3 else self.fmu.setReal)(vrs, values)

    def _has(self, name):
        return name in self.vars or f"{name}[1]" in self.vars

    def _get(self, name, n):
        vrs = self._refs(name, n)
        return np.array((self.fmu.getFloat64 if self.fmi3 else self.fmu.getReal)(vrs, n) if self.fmi3
                        else self.fmu.getReal(vrs))

    def _set_inputs(self, est: Estimates, refs: dict):
        for name, value in refs.items():
            if name == "grip" or not self._has(name):
                continue
            if name == "phase":
                vrs = self._refs(name, 1)
                (self.fmu.setInt32 if self.fmi3 else self.fmu.setInteger)(vrs, [int(value)])
            else:
                self._set(name, value)
        b, tg = est.base, est.target
        for name, value in (("r_C_O_est", b.r_C_O), ("v_C_O_est", b.v_C_O), ("q_O_C_est", b.q_O_C),
                            ("w_CO_C_est", b.w_CO_C), ("r_T_O_est", tg.r_T_O), ("v_T_O_est", tg.v_T_O),
                            ("q_O_T_est", tg.q_O_T), ("w_TO_T_est", tg.w_TO_T), ("r_G_O_est", tg.r_G_O),
                            ("q_O_G_est", tg.q_O_G), ("q_est", est.q_rad), ("qd_est", est.qd_rad_s)):
            if self._has(name):
                self._set(name, value)
        # G's velocity and rate follow from the target's (rigid attachment)
        w_T_O = quat.rotate(tg.q_O_T, tg.w_TO_T)
        if self._has("v_G_O_est"):
            self._set("v_G_O_est", tg.v_T_O + np.cross(w_T_O, tg.r_G_O - tg.r_T_O))
        if self._has("w_GO_G_est"):
            self._set("w_GO_G_est", quat.rotate(quat.conj(tg.q_O_G), w_T_O))

    def _outputs(self):
        return self._ns(**{name: self._get(name, n) for name, n in self.OUTPUTS.items()})

    def initial(self, t_s, est, refs: dict):
        if self.fmi3:
            self.fmu.enterInitializationMode(startTime=t_s)
        else:
            self.fmu.setupExperiment(startTime=t_s)
            self.fmu.enterInitializationMode()
        for name, value in self.parameters.items():
            self._set(name, value)
        self._set_inputs(est, refs)
        self.fmu.exitInitializationMode()
        return self._outputs()

    def step(self, t_s, dt_s, est, refs: dict):
        self._set_inputs(est, refs)
        self.fmu.doStep(t_s, dt_s)
        return self._outputs()

    def close(self):
        import shutil
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)
