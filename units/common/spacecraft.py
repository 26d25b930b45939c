"""Physical description of the two scenarios' spacecraft (paper Table 4) and the arm.

One home for the numbers that the plant FMU (as its parameter defaults), the
controller's nominal pinocchio model and the navigation's kinematics share.
SI units throughout; names carry frames (see docs/signals.md).

Kinematic convention (identical in the C plant, see units/plant/README.md):

* C is the geometric centre of the chaser bus; the bus CoM is at ``r_Ccom_C``.
* The arm is mounted on the +x_C face (the face toward the target): mount frame
  A0 at ``r_A0_C`` with ``q_C_A0`` (default: z_A0 = +x_C).
* Seven revolute joints, axes z-y-z-y-z-y-z (SRS). Joint frames are offset along
  the previous frame's z axis, never rotated (all joint placements are pure
  translations): J1 at A0, J2 at +li, J3 at +0, J4 at +l1 (elbow), J5 at +l2,
  J6 at +0 (wrist), J7 at +lf; the end-effector frame E is +lo beyond J7 with the
  J7 axes. ``q = 0`` is the fully stretched arm along z_A0 (singular).
* Body k is rigidly attached after joint k. Bodies 1, 3, 4, 6, 7 are solid
  cylinders carrying segments li, l1, l2, lf, lo (CoM half way); bodies 2 and 5
  are short joint housings (cylinder of length 2·radius, CoM at the joint).

Chosen values that Table 4 leaves open are marked "assumed" with the reason.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from . import quaternion as quat
from .arm_model import Q_Z_TO_X, Arm

DEG = np.pi / 180.0


def _vec(values) -> np.ndarray:
    return np.array(values, dtype=float)


def box_inertia(mass_kg: float, dims_m) -> np.ndarray:
    """Inertia (kg m^2) about the CoM of a homogeneous box of edges dims (x, y, z)."""
    a, b, c = dims_m
    return mass_kg / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


@dataclass(frozen=True)
class Tank:
    """Propellant tank with one equivalent 3-D spring-mass-damper slosh mode.

    The slosh mass is part of the bus mass (it is the moving share of the
    propellant); the plant takes it out of the rigid bus so that the total mass,
    CoM and inertia at rest are those of Table 4."""

    r_tank_C: np.ndarray
    slosh_mass_kg: float
    slosh_freq_Hz: float
    slosh_zeta: float


@dataclass(frozen=True)
class Chaser:
    mass_kg: float  # Table 4 wet mass at the start of capture, includes propellant
    bus_dims_m: np.ndarray  # edges along x_C, y_C, z_C
    inertia_C: np.ndarray  # 3x3 about the bus CoM, in C (Table 4 MoI, PoI)
    arm: Arm
    r_Ccom_C: np.ndarray = field(default_factory=lambda: np.zeros(3))
    array_dims_m: np.ndarray = field(default_factory=lambda: np.zeros(3))  # per wing; 0 = none
    tanks: tuple[Tank, ...] = ()
    r_imu_C: np.ndarray = field(default_factory=lambda: np.zeros(3))
    # body camera CS on the +x_C face, boresight (z_CS) toward the target
    r_CS_C: np.ndarray = field(default_factory=lambda: np.zeros(3))
    q_C_CS: np.ndarray = field(default_factory=lambda: Q_Z_TO_X.copy())
    # arm camera AS at the wrist, looking along z_E
    r_AS_E: np.ndarray = field(default_factory=lambda: _vec([0.0, 0.06, -0.05]))
    q_E_AS: np.ndarray = field(default_factory=lambda: quat.IDENTITY.copy())


@dataclass(frozen=True)
class Target:
    mass_kg: float  # total, panels included
    bus_dims_m: np.ndarray
    panel_dims_m: np.ndarray  # per panel (x, y, z in T); panels along +-y_T
    panel_mass_kg: float
    beam_length_m: float  # massless beam from the bus face to the panel edge
    r_G_T: np.ndarray  # grasping point
    q_T_G: np.ndarray  # z_G points into the target (the approach direction)
    flex_freq_Hz: float = 0.5
    flex_zeta: float = 0.01
    w_TO_T0: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def bus_mass_kg(self) -> float:
        return self.mass_kg - 2.0 * self.panel_mass_kg

    @property
    def bus_inertia_T(self) -> np.ndarray:
        """Homogeneous box (assumed: Table 4 gives no target MoI)."""
        return box_inertia(self.bus_mass_kg, self.bus_dims_m)

    def panel_centre_T(self, side: int) -> np.ndarray:
        """Centre of panel side=+1 / -1 at rest, in T."""
        y = 0.5 * self.bus_dims_m[1] + self.beam_length_m + 0.5 * self.panel_dims_m[1]
        return _vec([0.0, side * y, 0.0])

    @property
    def inertia_T(self) -> np.ndarray:
        """Total inertia about T (bus + both panels at rest)."""
        inertia = self.bus_inertia_T.copy()
        for side in (+1, -1):
            c = self.panel_centre_T(side)
            inertia += box_inertia(self.panel_mass_kg, self.panel_dims_m)
            inertia += self.panel_mass_kg * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
        return inertia


@dataclass(frozen=True)
class Orbit:
    altitude_m: float
    inclination_rad: float
    raan_rad: float = 0.0
    arg_latitude0_rad: float = 0.0


@dataclass(frozen=True)
class Scenario:
    """Spacecraft, orbit and initial relative state (in O) of one scenario."""

    name: str
    chaser: Chaser
    target: Target
    orbit: Orbit
    r_C_O0: np.ndarray
    q_O_C0: np.ndarray
    q0_rad: np.ndarray  # initial joint angles (bent, away from the q = 0 singularity)
    r_T_O0: np.ndarray = field(default_factory=lambda: np.zeros(3))
    q_O_T0: np.ndarray = field(default_factory=lambda: quat.IDENTITY.copy())
    target_attitude_hold: bool = False  # SC1: the target's AOCS keeps it nadir-pointing

    def with_(self, **changes) -> "Scenario":
        return replace(self, **changes)


# --- SC2: LEO, small constellation platform (paper §2.4) ---------------------

SC2_ARM = Arm(
    li_m=0.19, l1_m=0.8, l2_m=0.8, lf_m=0.21, lo_m=0.16,
    # assumed: ~6 kg long links (units/plant/README.md), lighter shoulder/wrist links
    link_masses_kg=(2.0, 1.0, 6.0, 6.0, 1.0, 2.0, 2.0),
    link_radius_m=0.05,
    r_A0_C=_vec([0.65, 0.0, 0.0]),  # centre of the +x_C face (bus x = 1.3 m)
)

SC2_CHASER = Chaser(
    mass_kg=372.0,
    bus_dims_m=_vec([1.3, 1.3, 1.7]),
    inertia_C=np.diag([200.0, 200.0, 140.0]),
    arm=SC2_ARM,
    # one tank at the bus centre, half full: 127 kg of propellant (372 - 245 kg
    # dry, §2.4); assumed slosh share 0.3 of it (first lateral mode of a
    # half-full spherical tank, order of Abramson NASA SP-106), 0.2 Hz, 5 %
    tanks=(Tank(r_tank_C=_vec([0.0, 0.0, 0.0]), slosh_mass_kg=38.0,
                slosh_freq_Hz=0.2, slosh_zeta=0.05),),
    r_imu_C=_vec([0.0, 0.0, 0.0]),
    r_CS_C=_vec([0.65, 0.3, 0.0]),
)

SC2_TARGET = Target(
    mass_kg=150.0,
    bus_dims_m=_vec([1.0, 1.0, 1.0]),
    panel_dims_m=_vec([1.0, 1.0, 0.01]),
    panel_mass_kg=7.56,  # paper §3.5; inside the 150 kg total (decision)
    beam_length_m=0.5,
    # grapple fixture 0.1 m proud of the -x_T face (the face toward the chaser)
    r_G_T=_vec([-0.6, 0.0, 0.0]),
    q_T_G=Q_Z_TO_X.copy(),
    flex_freq_Hz=0.5,
    flex_zeta=0.01,
    w_TO_T0=_vec([0.0, 2.5 * DEG, 0.0]),  # tumbling 2.5 deg/s about y_T (§2.4)
)

# Bent start (elbow folded, z_E along z_A0 = x_O): the end-effector starts on
# the approach axis 0.3 m short of the grasping point (§2.4), solved by IK.
SC2_Q0 = _vec([0.0, -1.3246, 0.0, 2.6491, 0.0, -1.3246, 0.0])

SC2 = Scenario(
    name="sc2-leo",
    chaser=SC2_CHASER,
    target=SC2_TARGET,
    orbit=Orbit(altitude_m=1210e3, inclination_rad=88.0 * DEG),
    r_C_O0=_vec([-2.5, 0.0, 0.0]),
    q_O_C0=quat.IDENTITY.copy(),
    q0_rad=SC2_Q0,
)

# --- SC1: GEO, telecom platform refuelling (paper §2.3) -----------------------

SC1_ARM = Arm(
    li_m=0.3, l1_m=1.15, l2_m=1.15, lf_m=0.4, lo_m=0.3,
    link_masses_kg=(4.0, 2.0, 15.0, 15.0, 2.0, 4.0, 4.0),  # assumed (units/plant/README.md)
    link_radius_m=0.08,
    r_A0_C=_vec([1.0, 0.0, 0.0]),  # centre of the +x_C face (bus x = 2 m)
)

SC1_CHASER = Chaser(
    mass_kg=1900.0,
    bus_dims_m=_vec([2.0, 2.3, 3.1]),
    inertia_C=np.diag([13.5e3, 2.0e3, 14.0e3]),
    arm=SC1_ARM,
    array_dims_m=_vec([2.1, 11.0, 0.01]),  # one wing per side along +-y_C
    # two tanks, 100 kg each of 200 kg (§2.3); assumed slosh share 0.4, 0.1 Hz, 5 %
    tanks=(Tank(r_tank_C=_vec([0.0, 0.5, 0.0]), slosh_mass_kg=40.0,
                slosh_freq_Hz=0.1, slosh_zeta=0.05),
           Tank(r_tank_C=_vec([0.0, -0.5, 0.0]), slosh_mass_kg=40.0,
                slosh_freq_Hz=0.1, slosh_zeta=0.05)),
    r_CS_C=_vec([1.0, 0.5, 0.0]),
)

SC1_TARGET = Target(
    mass_kg=2000.0,
    bus_dims_m=_vec([2.5, 2.8, 3.5]),
    panel_dims_m=_vec([2.5, 14.0, 0.01]),  # Table 4 SA dims, one wing per side (assumed)
    panel_mass_kg=50.0,  # assumed: ~1.4 kg/m^2 rigid array
    beam_length_m=0.5,
    r_G_T=_vec([-1.35, 0.0, 0.0]),
    q_T_G=Q_Z_TO_X.copy(),
    flex_freq_Hz=0.5,
    flex_zeta=0.01,
)

SC1 = Scenario(
    name="sc1-geo",
    chaser=SC1_CHASER,
    target=SC1_TARGET,
    orbit=Orbit(altitude_m=35786e3, inclination_rad=0.0),
    r_C_O0=_vec([-5.1, 0.0, 0.0]),
    q_O_C0=quat.IDENTITY.copy(),
    q0_rad=_vec([0.0, -1.0168, 0.0, 2.0336, 0.0, -1.0168, 0.0]),  # EE 0.54 m short of G (§2.3)
    target_attitude_hold=True,
)

SCENARIOS = {"sc1": SC1, "sc2": SC2}
