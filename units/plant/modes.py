"""In-situ mode frequencies of the assembled plant, measured in the time domain.

`proxops bench plant-modes [--scenario S ...]` excites one mode family at a time
on the whole plant of each scenario (its spacecraft data as the scenario file
gives them, composed by the master) (chaser, arm, slosh, target, panels; free space so the orbit does
not mix in) and reads its frequency off the zero crossings of the response:

* target panels: both released from the same bend (symmetric: the bus recoils
  along z_T) and from opposite bends (antisymmetric: the bus rolls about x_T),
  next to the cantilevered `f_flex` they are built from;
* chaser wings (SC1, m_array > 0): a 0.5 s force pulse along z_C (symmetric
  bend: the bus heaves) and a torque pulse about x_C (antisymmetric: the bus
  rolls), next to the cantilevered `f_array`;
* slosh pendulums under a constant thrust along x_C (the frequency follows the
  acceleration: sqrt(a/L) raised by the bus's recoil), next to sqrt(a/L);
* joint gears (drive_model 1, undamped, no friction): a small torque step on
  one rotor at a time, the dominant frequency of that gear's torque (FFT peak),
  next to sqrt(k/J_r) (link side clamped) and the two-mass sqrt(k (1/J_r +
  (H^-1)_jj)) (the other joints locked).

The joints stay as the scenario has them in the first three surveys: with the
nominal runs' harmonic drives (drive_model 1) the unpowered arm sticks in its
gears' friction, as the drives' position loop holds it in the runs, and the
sub-step is the scenario's (the plant refuses one too coarse for the gear
modes); with ideal joints the arm swings freely.

The numbers go into units/plant/README.md ("In-situ modes")."""
from __future__ import annotations

import argparse
import sys

import numpy as np

from proxops.units.common.scenario_data import from_scenario
from proxops.units.plant.cmodel import DebugPlant, load_library

FREE = dict(gravity=False, gravity_gradient=False, j2=False, third_body=False, srp=False, drag=False,
            w_TO_T0=[0.0, 0.0, 0.0])


def _survey_plant(lib, params: dict, h_int: float, **overrides) -> DebugPlant:
    """The scenario's plant in free space, initialised, sub-stepped at ``h_int``
    (or at the scenario's own sub-step where that is finer and the harmonic
    drives are on: their gear modes, 24-220 Hz, need it, and the plant refuses
    a coarser one)."""
    if int(params.get("drive_model", 0)) == 1:
        h_int = min(h_int, float(params.get("h_int", 1e-3)))
    plant = DebugPlant(lib, **{**params, **FREE, **overrides, "h_int": h_int})
    plant.initialize()
    return plant


def _frequency(samples: np.ndarray, dt: float) -> float:
    x = samples - np.mean(samples)
    crossings = np.where(np.diff(np.sign(x)) != 0)[0]
    if len(crossings) < 4:
        return 0.0
    return 0.5 / float(np.mean(np.diff(crossings))) / dt


def panel_modes(lib, params: dict, duration=20.0, dt=0.01) -> dict:
    out = {}
    for name, theta in (("symmetric", [0.01, -0.01]), ("antisymmetric", [0.01, 0.01])):
        plant = _survey_plant(lib, params, 0.002, slosh_enabled=False, theta_flex0=theta)
        out[name] = _ringing_frequency(plant, "theta_flex", duration, dt)
    return out


def _ringing_frequency(plant, variable: str, duration: float, dt: float) -> float:
    """Frequency (Hz) of the first element of ``variable`` ringing freely for ``duration``."""
    y = []
    for _ in range(int(duration / dt)):
        plant.step(dt)
        y.append(plant.get(variable)[0])
    return _frequency(np.array(y), dt)


def array_modes(lib, params: dict, duration=40.0, dt=0.01) -> dict:
    out = {}
    for name, force, torque in (("symmetric", [0.0, 0.0, 20.0], [0.0, 0.0, 0.0]),
                                ("antisymmetric", [0.0, 0.0, 0.0], [50.0, 0.0, 0.0])):
        plant = _survey_plant(lib, params, 0.002, slosh_enabled=False)
        plant.set("F_C", force)
        plant.set("tau_C", torque)
        plant.step(0.5)
        plant.set("F_C", [0.0, 0.0, 0.0])
        plant.set("tau_C", [0.0, 0.0, 0.0])
        out[name] = _ringing_frequency(plant, "theta_array", duration, dt)
    return out


def slosh_modes(lib, params: dict, force_N: float, duration=400.0, dt=0.1) -> list[dict]:
    """Each tank's pendulum under a constant force along x_C, started 0.1 rad
    off its trailing rest direction."""
    n = int(params.get("n_tanks", 1))
    d0 = []
    for _ in range(n):
        d0 += [-np.cos(0.1), np.sin(0.1), 0.0]
    d0 += [-1.0, 0.0, 0.0] * (2 - n)
    # the target far away: the chaser's thrust moves it, the target must not be hit
    plant = _survey_plant(lib, params, 0.01, flex_enabled=False, d_slosh0_C=d0, r_T_O0=[200.0, 0.0, 0.0])
    plant.set("F_C", [force_N, 0.0, 0.0])
    u, f_now = [], []
    for _ in range(int(duration / dt)):
        plant.step(dt)
        u.append(plant.get("u_slosh_C"))
        f_now.append(plant.get("f_slosh_now"))
    u, f_now = np.array(u), np.array(f_now)
    out = []
    for k in range(n):
        out.append({"measured_Hz": _frequency(u[:, 3 * k + 1], dt), "sqrt_a_over_L_Hz": float(np.median(f_now[:, k])),
                    "f_1g_Hz": float(plant.get("f_slosh")[k])})
    return out


def _peak_frequency(samples: np.ndarray, dt: float) -> float:
    """FFT peak (Hann window, parabolic interpolation between bins)."""
    x = (samples - np.mean(samples)) * np.hanning(len(samples))
    spec = np.abs(np.fft.rfft(x, 8 * len(x)))
    k = int(np.argmax(spec[1:])) + 1
    a, b, c = spec[k - 1], spec[k], spec[k + 1]
    return (k + 0.5 * (a - c) / (a - 2 * b + c)) / (8 * len(x) * dt)


def joint_modes(lib, params: dict, duration=1.0, dt=1e-4) -> list[dict]:
    """Each gear rung by a 0.01 N m step on its rotor, the rest of the plant
    free (slosh and panels frozen)."""
    base = {**params, **FREE, "slosh_enabled": False, "flex_enabled": False, "drive_model": 1,
            "c_gear": [0.0] * 7, "tau_coulomb": [0.0] * 7, "tau_breakaway": [0.0] * 7, "b_visc": [0.0] * 7,
            "h_int": 2e-5}
    out = []
    for j in range(7):
        plant = DebugPlant(lib, **base)
        plant.initialize()
        H = plant.crba(plant.state()[:plant.dims()[0]])
        k, J_r = plant.get("k_gear")[j], plant.get("gear_ratio")[j] ** 2 * plant.get("J_motor")[j]
        tau = np.zeros(7)
        tau[j] = 0.01
        plant.set("tau_q", tau)
        y = []
        for _ in range(int(duration / dt)):
            plant.step(dt)
            y.append(plant.get("tau_gear")[j])
        out.append({"measured_Hz": _peak_frequency(np.array(y), dt),
                    "clamped_Hz": float(np.sqrt(k / J_r) / (2 * np.pi)),
                    "two_mass_Hz": float(np.sqrt(k * (1 / J_r + np.linalg.inv(H)[6 + j, 6 + j])) / (2 * np.pi))})
    return out


# the paper's two scenarios, surveyed when none is given
SURVEYS = ("sc2-leo", "sc1-geo")
FIRING = 2   # the slosh survey's thrust: two of the scenario's thrusters firing


def survey_force(compose, scenario: str) -> float:
    """Thrust along x_C for the slosh survey, N: FIRING x the scenario's thruster
    (its thrusters instance's thrust_N), or one error line naming what is missing."""
    try:
        thrust = from_scenario(compose, scenario, "thrusters").get("thrust_N")
    except ValueError as exc:
        raise SystemExit(f"error: {exc}; give the slosh survey's thrust with --force") from None
    if thrust is None:
        raise SystemExit(f"error: {scenario}: the thrusters instance has no parameter thrust_N; "
                         "give the slosh survey's thrust with --force")
    return FIRING * float(thrust)


def main(argv=None, compose=None) -> int:
    ap = argparse.ArgumentParser(prog="proxops bench plant-modes", description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", action="append", help=f"scenario(s) (default: {', '.join(SURVEYS)})")
    ap.add_argument("--force", type=float, help="thrust along x_C for the slosh survey, N "
                                                f"(default: {FIRING} x the scenario's thrusters' thrust_N)")
    args = ap.parse_args(argv)
    lib = load_library()
    for name in args.scenario or list(SURVEYS):
        force = args.force or survey_force(compose, name)
        params = from_scenario(compose, name, "plant")   # FREE switches the environment off
        try:
            _survey(lib, name, params, force)
        except RuntimeError as exc:   # the plant refused a parameter: its one line
            print(f"error: {name}: plant: {exc}", file=sys.stderr)
            return 1
    return 0


def _survey(lib, name: str, params: dict, force: float) -> None:
    joints = "harmonic drives" if int(params.get("drive_model", 0)) == 1 else "ideal joints"
    print(f"{name}: arm on {joints} in the panel, wing and slosh surveys")
    panels = panel_modes(lib, params)
    print(f"{name}: panels f_flex = {params['f_flex']} Hz (cantilevered) -> symmetric "
          f"{panels['symmetric']:.3f} Hz, antisymmetric {panels['antisymmetric']:.3f} Hz")
    if params.get("m_array", 0.0) > 0.0:
        wings = array_modes(lib, params)
        print(f"{name}: chaser wings f_array = {params['f_array']} Hz (cantilevered) -> symmetric "
              f"{wings['symmetric']:.3f} Hz, antisymmetric {wings['antisymmetric']:.3f} Hz")
    for k, m in enumerate(slosh_modes(lib, params, force)):
        print(f"{name}: slosh tank {k + 1} ({m['f_1g_Hz']:.3f} Hz at 1 g) under {force} N along x_C: "
              f"sqrt(a/L) = {m['sqrt_a_over_L_Hz']:.4f} Hz, measured {m['measured_Hz']:.4f} Hz")
    for j, m in enumerate(joint_modes(lib, params)):
        print(f"{name}: gear of joint {j + 1}: sqrt(k/J_r) = {m['clamped_Hz']:.1f} Hz, two-mass "
              f"{m['two_mass_Hz']:.1f} Hz, measured {m['measured_Hz']:.1f} Hz")
