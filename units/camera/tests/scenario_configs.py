"""Camera configurations for tests, from the scenario files: the four cameras of
the paper's scenarios (SC2/SC1, body/arm) with the spacecraft data and lens their
scenario gives the instance (slave.spacecraft_config), every other setting at
the unit's default; ``changes`` replace CameraConfig fields."""
from __future__ import annotations

from proxops.units.camera.bench import CAMERAS  # (scenario, instance) of each paper camera
from proxops.units.camera.model import CameraConfig
from proxops.units.camera.slave import LENS_PARAMETERS, SYSTEM_PARAMETERS, spacecraft_config
from proxops.units.common.tests.scenario_data import instance_parameters


def fmu_parameters(name: str) -> dict:
    """The camera's spacecraft data and lens as its scenario sets them (slave names)."""
    params = instance_parameters(*CAMERAS[name])
    return {k: v for k, v in params.items() if k in SYSTEM_PARAMETERS + LENS_PARAMETERS}


def config(name: str, **changes) -> CameraConfig:
    return spacecraft_config(instance_parameters(*CAMERAS[name]), **changes)


def sc2_body(**changes) -> CameraConfig:
    return config("sc2_body", **changes)


def sc2_arm(**changes) -> CameraConfig:
    return config("sc2_arm", **changes)


def sc1_body(**changes) -> CameraConfig:
    return config("sc1_body", **changes)


def sc1_arm(**changes) -> CameraConfig:
    return config("sc1_arm", **changes)


PRESETS = {key: (lambda key: lambda **changes: config(key, **changes))(key) for key in CAMERAS}
