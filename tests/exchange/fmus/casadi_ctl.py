"""A control law exported by another tool: written symbolically in CasADi and
exported with CasADi's own FMU export (DaeBuilder.export_fmu, compile_fmu,
pack_fmu; CasADi 3.8), the way a partner who uses CasADi would deliver one. No
proxops code: ``python casadi_ctl.py OUT_DIR`` writes ``OUT_DIR/casadi_ctl.fmu``
(FMPy is used only for its copy of the FMI 3.0 headers).

The law is foreign_ctl3.py's, under other names (PD base hold on the guidance
references, diagonal computed-torque joints around the guidance joint
trajectory before the capture, computed torque with the stack's constant
joint-space inertia and Table 9's phase-B gains of joint 1 after it, switched
by time at ``T_HOLD_S``; clipped to the drives' 10 N m; the FMU's independent
variable ``time`` is the law's only input beyond the ports): the same
equations from two tools,
so the tests compare their commands. Like that law it reads neither the phase
nor the target, grasp-point and end-effector ports, which the control slot marks
optional; CasADi 3.8.2's FMU could not take the phase anyway (its wrapper answers
every Int32 and Boolean get or set with fmi3Fatal).

What CasADi 3.8.2's export gives, and what this script does about it:
* FMI 3.0 model exchange only (no co-simulation interface). The law has no state:
  every output is an algebraic function of the inputs, so the master's model-
  exchange integration only evaluates it at each communication point.
* An array variable (``dimension=[n]``) is written without its ``<Dimension>``
  element, i.e. as a scalar with n start values. The law therefore uses scalar
  variables named ``chaser_pos[1]`` ... (structured names), which a mapping
  addresses as one vector port.
* Units are written as ``unit="deg"`` attributes but no ``<UnitDefinitions>``:
  :func:`add_unit_definitions` adds the definitions of the units used, with their
  FMI base units and factors (deg = pi/180 rad, kN = 1000 N), and nothing else.
"""
from __future__ import annotations

import math
import os
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import casadi as ca

DEG = math.pi / 180.0
MASS_KG = 392.0                                    # SC2 chaser with its arm
INERTIA_KGM2 = [200.0, 220.0, 160.0]               # bus principal moments
# diagonal of the free-floating joint-space inertia at the SC2 start pose
JOINT_INERTIA_KGM2 = [2.2188, 4.1638, 1.6058, 4.8563, 0.1849, 0.1971, 0.0025]
BASE_WN = 1.0         # rad/s, position loop
ATT_WN = 1.0          # rad/s, attitude loop
JOINT_WN = 8.0        # rad/s, joint loops
JOINT_TAU_MAX = 10.0  # N.m, the drives' limit
T_HOLD_S = 20.5       # s, post-capture from here (t_grasp 20 s + 0.5 s capture)
# the free-floating stack's joint-space inertia at the SC2 capture pose (kg m2)
STACK_INERTIA_KGM2 = [
    [49.0291, 0.000636333, 17.3986, 0.00123165, 46.7612, 0.000723633, 26.9911],
    [0.000636333, 77.3562, 5.10938e-05, 66.0009, -0.000542167, 35.4831, -0.000511443],
    [17.3986, 5.10938e-05, 64.3898, -0.000580782, 32.3539, -0.000532945, -9.89456],
    [0.00123165, 66.0009, -0.000580782, 121.13, -0.000165281, 94.9468, -2.92297e-06],
    [46.7612, -0.000542167, 32.3539, -0.000165281, 60.0469, -0.000160363, 38.1598],
    [0.000723633, 35.4831, -0.000532945, 94.9468, -0.000160363, 87.5245, -1.64487e-05],
    [26.9911, -0.000511443, -9.89456, -2.92297e-06, 38.1598, -1.64487e-05, 50.6254]]
KP_JOINT_B = 0.46     # 1/s2, Table 9's phase-B joint 1 gains for every joint
KD_JOINT_B = 12.69    # 1/s

INPUTS = [  # (name, length, unit); start: the unit quaternion for length 4
    ("pos_est", 3, "m"), ("vel_est", 3, "m/s"), ("att_est", 4, "1"), ("rate_est", 3, "deg/s"),
    ("joints_est", 7, "deg"), ("joint_rates_est", 7, "deg/s"),
    ("pos_ref", 3, "m"), ("vel_ref", 3, "m/s"), ("acc_ref", 3, "m/s2"),
    ("att_ref", 4, "1"), ("rate_ref", 3, "deg/s"),
    ("joints_ref", 7, "deg"), ("joint_rates_ref", 7, "deg/s"), ("joint_accs_ref", 7, "deg/s2"),
]
OUTPUTS = [("thrust", 3, "kN"), ("thrust_torque", 3, "N.m"), ("wheel_torque", 3, "N.m"),
           ("joint_torque", 7, "N.m")]
# FMI 3.0 <BaseUnit> exponents and factor of each unit the law uses
UNIT_DEFINITIONS = {
    "m": dict(m=1), "m/s": dict(m=1, s=-1), "m/s2": dict(m=1, s=-2), "1": {},
    "deg": dict(rad=1, factor=DEG), "deg/s": dict(rad=1, s=-1, factor=DEG),
    "deg/s2": dict(rad=1, s=-2, factor=DEG), "kN": dict(kg=1, m=1, s=-2, factor=1000.0),
    "N.m": dict(kg=1, m=2, s=-2),
}


def _vector(dae, name, n, causality, unit):
    start = [1.0, 0.0, 0.0, 0.0] if n == 4 else [0.0] * n
    opts = [dict(unit=unit, **({"start": start[k]} if causality == "input" else {})) for k in range(n)]
    return ca.vertcat(*[dae.add(f"{name}[{k + 1}]", causality, opts[k]) for k in range(n)])


def _rotation(q):
    """Rotation matrix of the scalar-first unit quaternion q (body -> O)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    return ca.blockcat([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _conj_mul(q0, q):
    """conj(q0) * q for scalar-first quaternions: the rotation from q0 to q."""
    w0, v0 = q0[0], -q0[1:]
    w, v = q[0], q[1:]
    return ca.vertcat(w0 * w - ca.dot(v0, v), w0 * v + w * v0 + ca.cross(v0, v))


def law(u: dict, t) -> dict:
    """Symbolic commands from the inputs ``u`` at time ``t`` (SI inside, the FMU's
    units at the edge)."""
    e_r = u["pos_ref"] - u["pos_est"]
    e_v = u["vel_ref"] - u["vel_est"]
    accel_O = u["acc_ref"] + BASE_WN ** 2 * e_r + 2.0 * BASE_WN * e_v
    thrust_kN = _rotation(u["att_est"]).T @ (MASS_KG * accel_O) / 1000.0
    dq = _conj_mul(u["att_est"], u["att_ref"])
    dq = ca.if_else(dq[0] < 0, -dq, dq)          # the shorter way round
    e_w = (u["rate_ref"] - u["rate_est"]) * DEG
    wheel_torque = ca.DM(INERTIA_KGM2) * (ATT_WN ** 2 * 2.0 * dq[1:] + 2.0 * ATT_WN * e_w)
    inertia = ca.DM(JOINT_INERTIA_KGM2)
    e_q = (u["joints_ref"] - u["joints_est"]) * DEG
    e_qd = (u["joint_rates_ref"] - u["joint_rates_est"]) * DEG
    qdd_ref = u["joint_accs_ref"] * DEG
    tau_A = inertia * (qdd_ref + JOINT_WN ** 2 * e_q + 2.0 * JOINT_WN * e_qd)
    tau_B = ca.DM(STACK_INERTIA_KGM2) @ (qdd_ref + KP_JOINT_B * e_q + KD_JOINT_B * e_qd)
    tau = ca.if_else(t >= T_HOLD_S, tau_B, tau_A)
    tau = ca.fmin(ca.fmax(tau, -JOINT_TAU_MAX), JOINT_TAU_MAX)
    return {"thrust": thrust_kN, "thrust_torque": ca.DM.zeros(3),
            "wheel_torque": wheel_torque, "joint_torque": tau}


def model() -> ca.DaeBuilder:
    dae = ca.DaeBuilder("casadi_ctl")
    t = dae.add("time", "independent")
    u = {name: _vector(dae, name, n, "input", unit) for name, n, unit in INPUTS}
    commands = law(u, t)
    for name, n, unit in OUTPUTS:
        y = _vector(dae, name, n, "output", unit)
        for k in range(n):
            dae.eq(y[k], commands[name][k])
    return dae


def add_unit_definitions(fmu: Path):
    """Write the <UnitDefinitions> CasADi leaves out, for the units the FMU uses."""
    with zipfile.ZipFile(fmu) as z:
        members = {i.filename: z.read(i.filename) for i in z.infolist()}
    root = ET.fromstring(members["modelDescription.xml"])
    used = sorted({v.get("unit") for v in root.iter() if v.get("unit")})
    defs = ET.Element("UnitDefinitions")
    for name in used:
        base = {k: (repr(v) if k == "factor" else str(v)) for k, v in UNIT_DEFINITIONS[name].items()}
        ET.SubElement(ET.SubElement(defs, "Unit", name=name), "BaseUnit", base)
    # FMI 3.0 order: the interface elements, then UnitDefinitions, then ModelVariables
    root.insert(list(root).index(root.find("ModelVariables")), defs)
    members["modelDescription.xml"] = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in members.items():
            z.writestr(name, data)


def export(out_dir: Path, include_dir: Path, repair_units: bool = True) -> Path:
    """Export, compile (CasADi's shell compiler: the system C compiler, the FMI 3.0
    headers from ``include_dir``) and pack the FMU into ``out_dir``."""
    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    dae = model()
    cwd = os.getcwd()
    os.chdir(out_dir)          # CasADi writes and compiles in the working directory
    try:
        files = dae.export_fmu({"no_warning": True})
        files = dae.compile_fmu(files, {"include_dirs": [str(include_dir)]})
        fmu = Path(dae.pack_fmu(files, {})).resolve()
    finally:
        os.chdir(cwd)
    if repair_units:
        add_unit_definitions(fmu)
    return fmu


if __name__ == "__main__":
    # python casadi_ctl.py OUT_DIR [--as-exported]: --as-exported leaves out the
    # unit-definition repair (the tests show what the checker says of CasADi's own file)
    import fmpy
    print(export(Path(sys.argv[1]), Path(fmpy.__file__).parent / "c-code",
                 repair_units="--as-exported" not in sys.argv[2:]))
