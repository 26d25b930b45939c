"""Equivalent pendulum of the first lateral slosh mode, from tank geometry and fill.

The plant models each tank's sloshing propellant as a 3-D pendulum (paper §5,
ref. [58]): a point mass m_1 on a massless rod of length L_1, hinged at the tank
centre. Under an acceleration a normal to the free surface it swings at
omega_1 = sqrt(a / L_1), so the frequency follows the bus acceleration and
vanishes in free drift.

Parameters of the first mode of an upright circular cylinder with a flat bottom,
radius R, liquid depth h (potential-flow solution; NASA SP-106, H. N. Abramson
(ed.), "The Dynamic Behavior of Liquids in Moving Containers", 1966, ch. 6;
F. T. Dodge, "The New 'Dynamic Behavior of Liquids in Moving Containers'",
Southwest Research Institute, 2000, §3.2, pendulum analogy of the cylindrical
tank), with xi_1 = 1.8412 the first root of J_1'(xi) = 0:

    omega_1^2 = (a xi_1 / R) tanh(xi_1 h / R)
    L_1       = a / omega_1^2 = R / (xi_1 tanh(xi_1 h / R))
    m_1 / m_F = 2 tanh(xi_1 h / R) / (xi_1 (xi_1^2 - 1) h / R)

m_F the liquid mass. The paper's tanks are spherical (SC1, §2.3), for which
SP-106 gives the mode parameters only as curves; we use the cylinder of the
sphere's radius and volume (height 4R/3), a stated approximation. The plant
receives m_1 and the 1-g frequency f_1g = sqrt(g0 / L_1) / (2 pi) (the way
ground-test slosh data are quoted); its Monte Carlo disperses that frequency.

The module holds no spacecraft: :func:`tank_entries` (and ``python -m
proxops.units.plant.slosh --tank CAPACITY_KG FILL DENSITY``) turns a scenario's
tanks into the [system.tanks] lines the scenario writes.
"""
from __future__ import annotations

import math
import sys

G0 = 9.80665  # m/s^2, standard gravity (the f_slosh reference)
XI_1 = 1.8412  # first root of J_1'(xi) = 0

# propellant densities (kg/m^3, at about 20 degC): hydrazine, MON-3, MMH. Which
# tank holds what, its capacity and its fill are the scenario's ([system.tanks]
# and its comment), not this module's.
RHO_N2H4, RHO_NTO, RHO_MMH = 1004.0, 1440.0, 875.0


def cylinder_pendulum(radius_m: float, depth_m: float, liquid_kg: float) -> dict:
    """First-mode pendulum of a flat-bottomed upright cylinder (formulas above)."""
    if not (radius_m > 0 and depth_m > 0 and liquid_kg > 0):
        raise ValueError(f"tank radius, liquid depth and mass must be > 0 (got {radius_m}, {depth_m}, {liquid_kg})")
    th = math.tanh(XI_1 * depth_m / radius_m)
    length = radius_m / (XI_1 * th)
    mass = liquid_kg * 2.0 * th / (XI_1 * (XI_1**2 - 1.0) * depth_m / radius_m)
    return {"m_slosh": mass, "L_slosh": length, "f_slosh": math.sqrt(G0 / length) / (2.0 * math.pi)}


def spherical_tank_pendulum(capacity_kg: float, fill: float, density: float) -> dict:
    """Pendulum of a spherical tank of `capacity_kg` filled to the fraction
    `fill` (by volume), through the equal-volume cylinder of the same radius."""
    if not 0.0 < fill <= 1.0:
        raise ValueError(f"fill fraction must be in (0, 1], got {fill}")
    radius = (3.0 * capacity_kg / density / (4.0 * math.pi)) ** (1.0 / 3.0)
    height = 4.0 * radius / 3.0
    out = cylinder_pendulum(radius, fill * height, fill * capacity_kg)
    out["R_tank"] = radius
    return out


def tank_entries(tanks) -> dict:
    """The ``[system.tanks]`` masses and 1-g frequencies of a scenario's tanks,
    each (capacity kg, fill fraction, density kg/m^3) a spherical tank: what a
    scenario writes (with its sources), as ``m_slosh_kg`` and ``f_slosh_Hz``."""
    modes = [spherical_tank_pendulum(*tank) for tank in tanks]
    return {"m_slosh_kg": [m["m_slosh"] for m in modes], "f_slosh_Hz": [m["f_slosh"] for m in modes]}


def main(argv: list[str] | None = None) -> int:
    """``python -m proxops.units.plant.slosh --tank CAPACITY_KG FILL DENSITY [--tank ...]``:
    prints the [system.tanks] lines of those tanks."""
    import argparse
    ap = argparse.ArgumentParser(prog="python -m proxops.units.plant.slosh", description=main.__doc__.splitlines()[0])
    ap.add_argument("--tank", nargs=3, type=float, action="append", required=True,
                    metavar=("CAPACITY_KG", "FILL", "DENSITY_KG_M3"),
                    help=f"one spherical tank (densities: hydrazine {RHO_N2H4:g}, MON-3 {RHO_NTO:g}, MMH {RHO_MMH:g})")
    args = ap.parse_args(argv)
    try:
        entries = tank_entries(args.tank)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for key, values in entries.items():
        print(f"{key} = [{', '.join(repr(v) for v in values)}]")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
