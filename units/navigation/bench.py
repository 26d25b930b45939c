"""Accuracy and cost of the navigation function on a synthetic scene.

    proxops bench navigation [--scenario sc2-leo] [--seconds 60] [--step 0.02] [--seed 1]

The navigation takes the parameters the scenario gives its instance; the scene
(synthetic.py: chaser 2.5 m behind a target tumbling at 2.5 deg/s) is SC2's.

Prints, per estimate, the RMS and worst error after convergence (second half of
the run) next to the filter's own 1-sigma, and the CPU time per step.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from proxops.units.common import quaternion as quat

from proxops.units.common.scenario_data import from_scenario

from . import synthetic as syn
from .model import Navigation, default_parameters

DEG = np.pi / 180.0

# (label, unit, scale, error function, covariance key)
QUANTITIES = (
    ("chaser position", "mm", 1e3, lambda o, t: o["r_C_O_est"] - t["r_C_O"], "P_r_C_O"),
    ("chaser velocity", "mm/s", 1e3, lambda o, t: o["v_C_O_est"] - t["v_C_O"], "P_v_C_O"),
    ("chaser attitude", "arcsec", 3600 / DEG,
     lambda o, t: quat.to_rotvec(quat.mul(quat.conj(o["q_O_C_est"]), t["q_O_C"])), "P_att_C"),
    ("chaser rate", "deg/s", 1 / DEG, lambda o, t: o["w_CO_C_est"] - t["w_CO_C"], "P_w_CO_C"),
    ("target attitude", "deg", 1 / DEG,
     lambda o, t: quat.to_rotvec(quat.mul(quat.conj(o["q_O_T_est"]), t["q_O_T"])), "P_att_T"),
    ("target rate", "deg/s", 1 / DEG, lambda o, t: o["w_TO_T_est"] - t["w_TO_T"], "P_w_TO_T"),
    ("grasp position", "mm", 1e3, lambda o, t: o["r_G_O_est"] - t["r_G_O"], "P_r_G_O"),
    ("grasp velocity", "mm/s", 1e3, lambda o, t: o["v_G_O_est"] - t["v_G_O"], "P_v_G_O"),
    ("grasp attitude", "deg", 1 / DEG,
     lambda o, t: quat.to_rotvec(quat.mul(quat.conj(o["q_O_G_est"]), t["q_O_G"])), "P_att_G"),
    ("grasp rate", "deg/s", 1 / DEG, lambda o, t: o["w_GO_G_est"] - t["w_GO_G"], "P_w_GO_G"),
)


def scene_config(step_s: float) -> syn.SceneConfig:
    """2 Hz cameras with 0.1 s latency, 1 Hz GNSS, star tracker every step."""
    fine = 0.01 if round(step_s / 0.01) * 0.01 == step_s else step_s
    per_second = int(round(1.0 / step_s))
    return syn.SceneConfig(
        relative=syn.RelativeTruthConfig(dt_fine_s=fine, r_CT_H0=syn.R_H_O @ np.array([-2.5, 0.0, 0.0])),
        dt_nav_s=step_s, cs_period_steps=per_second // 2, as_period_steps=per_second // 2,
        cs_latency_steps=max(1, int(round(0.1 / step_s))), as_latency_steps=max(1, int(round(0.1 / step_s))),
        gnss_period_steps=per_second)


def run(seconds: float, step_s: float, seed: int, parameters: dict):
    p = default_parameters(**parameters)
    inputs, truths = syn.scene(p, scene_config(step_s), seconds, seed)
    nav = Navigation(p)
    outs = [nav.initial(0.0, inputs[0])]
    c0 = time.process_time()
    for k in range(len(inputs) - 1):
        outs.append(nav.step(k * step_s, step_s, inputs[k + 1]))
    cpu_ms = (time.process_time() - c0) / (len(inputs) - 1) * 1e3
    return nav, outs, truths, cpu_ms


def main(argv=None, compose=None) -> int:
    ap = argparse.ArgumentParser(prog="proxops bench navigation")
    ap.add_argument("--scenario", default="sc2-leo", help="the navigation's parameters are this scenario's")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--step", type=float, default=0.02, help="navigation step [s]")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)
    nav, outs, truths, cpu_ms = run(a.seconds, a.step, a.seed, from_scenario(compose, a.scenario, "navigation"))
    half = [(o, t) for o, t in zip(outs, truths) if t["t"] >= a.seconds / 2]
    print(f"{a.scenario}'s navigation on the synthetic scene, {a.seconds:g} s at {a.step:g} s steps, seed {a.seed}; "
          f"statistics over the second half")
    print(f"{'estimate':16s} {'unit':>7s} {'rms err':>10s} {'max err':>10s} {'filter 1-sigma':>15s}")
    for label, unit, scale, err, cov in QUANTITIES:
        e = np.array([np.linalg.norm(err(o, t)) for o, t in half]) * scale
        sig = np.mean([np.sqrt(np.sum(o[cov])) for o, _ in half]) * scale
        print(f"{label:16s} {unit:>7s} {np.sqrt(np.mean(e ** 2)):10.4g} {e.max():10.4g} {sig:15.4g}")
    print(f"rejected: body camera {nav.tc.kf.n_rejected}, arm camera/FK {nav.ge.kf.n_rejected}")
    print(f"CPU per step: {cpu_ms:.3f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
