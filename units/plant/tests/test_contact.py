"""Clearance between the simplified shapes, against hand-computed geometry."""
import numpy as np
import pytest

from proxops.units.common import quaternion as quat
from proxops.units.plant.tests.scenario_plant import scenario_plant

STILL = dict(gravity=False, w_TO_T0=[0.0, 0.0, 0.0])
LINK7, TARGET = 7, 9  # body indices: bus 0, links 1..7, slosh 8, target 9


def _face_in_front_of_E(lib, gap):
    """Target bus face (-x_T) at `gap` beyond the end-effector tip E, on the approach axis."""
    probe = scenario_plant(lib, **STILL)
    probe.initialize()
    r_E = probe.get("r_E_O")
    return scenario_plant(lib, **STILL, r_T_O0=r_E + [gap + 0.5, 0.0, 0.0])


@pytest.mark.parametrize("gap", [0.4, 0.2, 0.08])
def test_capsule_to_box_clearance(lib, gap):
    plant = _face_in_front_of_E(lib, gap)
    plant.initialize()
    clearance, pair, _ = plant.clearance()
    radius = plant.get("r_link")
    assert clearance == pytest.approx(gap - radius, abs=1e-7)
    assert set(pair) == {LINK7, TARGET}
    assert plant.get("clearance") == pytest.approx(gap - radius, abs=1e-7)
    assert plant.get("contact") == 0


def test_overlap_gives_zero_clearance_and_contact(lib):
    plant = _face_in_front_of_E(lib, 0.02)  # closer than the link radius
    plant.initialize()
    assert plant.get("clearance") == 0.0
    assert plant.get("contact") == 1


def test_box_to_box_clearance(lib):
    """Target beside the chaser, turned so its panels point along x_O: the closest
    pair is bus face to bus face, 2.5 - 0.65 - 0.5 = 1.35 m apart."""
    q_O_T = quat.from_axis_angle([0, 0, 1], np.pi / 2)
    plant = scenario_plant(lib, **STILL, r_T_O0=[-2.5, 2.5, 0.0], q_O_T0=q_O_T)
    plant.initialize()
    clearance, pair, _ = plant.clearance()
    assert clearance == pytest.approx(1.35, abs=1e-7)
    assert set(pair) == {0, TARGET}


def test_self_clearance_of_the_default_arm(lib):
    """Straight wrist: the l2 and lo capsules end lf apart at J5 and J7."""
    plant = scenario_plant(lib, **STILL)
    plant.initialize()
    lf = plant.get("l_arm")[3]
    assert plant.get("self_clearance") == pytest.approx(lf - 2 * plant.get("r_link"), abs=1e-9)
    # folding the elbow into the bus makes the arm touch its own bus
    folded = scenario_plant(lib, **STILL, q0=[0.0, 1.6, 0.0, 1.5, 0.0, 0.0, 0.0])
    folded.initialize()
    assert folded.get("self_clearance") == 0.0 and folded.get("contact") == 1
