"""camera_ideal: truth plus the calibrated noise, same contract as the camera."""
import numpy as np
import pytest

from proxops.units.build import build_unit
from proxops.units.camera.geometry import Poses
from proxops.units.camera_ideal.model import IdealCameraConfig, IdealCameraModel
from proxops.units.camera_ideal.slave import SYSTEM_PARAMETERS
from proxops.units.common import quaternion as quat
from proxops.units.common.tests import scenario_data
from proxops.units.common.tests.fmu_helpers import Driven
from proxops.units.common.tests.twin_checks import check_fmu_fits_slot



def _replacing(scenario: str, instance: str) -> dict:
    """The parameters camera_ideal gets in ``instance`` of a scenario file with
    ``--replace instance=camera_ideal`` (its SYSTEM_PARAMETERS only)."""
    from proxops.master import scenario as scenario_mod
    sc = scenario_mod.load(scenario_data.SCENARIOS / scenario)
    scenario_mod.apply_overrides(sc, replaces=[f"{instance}=camera_ideal"])
    given = sc.instances[instance].parameters
    return {k: np.asarray(given[k], float) for k in SYSTEM_PARAMETERS}


# SC2's body camera: its mounting and marker frame, and its error model, as the
# scenario gives them to camera_ideal in that slot
SC2_BODY = _replacing("sc2_leo.toml", "camera_cs")


def test_every_camera_slot_gets_the_error_model_of_the_scenario():
    """Both slots of both spacecraft get an error model from the scenario, not the
    unit's neutral start (no noise): today the SC2 body camera's fit in all four
    (units/camera_ideal/README.md)."""
    neutral = IdealCameraConfig()
    fit = {"sigma_pos_1m": [1.88e-4, 9.4e-5, 2.99e-4], "pos_exponent": [0.59, 1.18, 2.52],
           "sigma_att_1m": [2.31e-3, 2.02e-3, 3.59e-4], "att_exponent": [1.22, 0.80, 0.92]}  # the README row
    for scenario in ("sc2_leo.toml", "sc1_geo.toml"):
        for instance in ("camera_cs", "camera_as"):
            given = _replacing(scenario, instance)
            for name, row in fit.items():
                assert np.array_equal(given[name], row), (scenario, instance, name)
                assert np.any(given[name] != getattr(neutral, name)), (scenario, instance, name)


def _config(**changes) -> IdealCameraConfig:
    return IdealCameraConfig(**SC2_BODY, **changes)


def _mount(driven):
    for name, value in SC2_BODY.items():   # mounting and error model
        driven.set(name, value.tolist())


def _poses(x_chaser=-2.5, q_O_T=quat.IDENTITY):
    return Poses(np.array([x_chaser, 0.0, 0.0]), quat.IDENTITY.copy(), np.zeros(3), np.asarray(q_O_T, float))


def test_noise_has_the_calibrated_statistics():
    model = IdealCameraModel(_config(seed=3))
    p = _poses()
    r_true, q_true = model.true_feature_pose(p)
    d = np.linalg.norm(r_true)
    samples = [model.measure(0.2 * k, p) for k in range(600)]
    assert all(s["valid"] for s in samples)
    dr = np.array([s["r_F_S"] for s in samples]) - r_true
    dphi = np.array([quat.to_rotvec(quat.mul(s["q_S_F"], quat.conj(q_true))) for s in samples])
    cfg = model.cfg
    sigma_r = cfg.sigma_pos_1m * d ** cfg.pos_exponent
    sigma_q = cfg.sigma_att_1m * d ** cfg.att_exponent
    assert np.allclose(dr.std(axis=0), sigma_r, rtol=0.12)
    assert np.allclose(dphi.std(axis=0), sigma_q, rtol=0.12)
    assert np.all(np.abs(dr.mean(axis=0)) < 4 * sigma_r / np.sqrt(len(samples)))


def test_same_seed_same_numbers_whatever_the_step():
    p = _poses()
    a = IdealCameraModel(_config(seed=1))
    b = IdealCameraModel(_config(seed=1))
    c = IdealCameraModel(_config(seed=2))
    out_a = [a.step(0.2 * k, p, 0.2 * (k + 1)) for k in range(3)]
    out_b = [b.step(0.1 * k, p, 0.1 * (k + 1)) for k in range(5)]
    assert np.array_equal(out_a[2]["r_F_S"], out_b[4]["r_F_S"])  # both: the image of t = 0.4 s
    assert not np.array_equal(out_a[2]["r_F_S"], c.step(0.4, p, 0.6)["r_F_S"])


def test_no_fix_out_of_view_or_range():
    model = IdealCameraModel(_config(max_range_m=5.0, max_view_angle_rad=np.deg2rad(70)))
    assert model.measure(0.0, _poses())["valid"]
    assert not model.measure(0.0, _poses(x_chaser=-7.0))["valid"]  # beyond max range
    assert not model.measure(0.0, _poses(x_chaser=+2.5))["valid"]  # target behind the camera
    turned = _poses(q_O_T=quat.from_axis_angle([0, 1, 0], np.deg2rad(80)))
    out = model.measure(0.0, turned)
    assert not out["valid"] and np.array_equal(out["r_F_S"], np.zeros(3))


@pytest.fixture(scope="module")
def fmu():
    return build_unit("camera_ideal")


def test_fmu_fits_the_camera_slot(fmu):
    check_fmu_fits_slot(fmu, "camera")


def test_fmu_outputs_truth_plus_small_noise(fmu):
    d = Driven(fmu, instance_name="cs_ideal")
    try:
        _mount(d)
        p = _poses()
        d.initialise(r_B_O=p.r_B_O.tolist(), q_O_B=p.q_O_B.tolist(), r_T_O=[0.0, 0.0, 0.0],
                     q_O_T=[1.0, 0.0, 0.0, 0.0])
        d.step(0.0, 0.2)
        r_true, q_true = IdealCameraModel(_config()).true_feature_pose(p)
        assert d.get("valid") == [True] and d.get("t_image") == [0.0]
        err = np.linalg.norm(np.array(d.get("r_F_S", 3)) - r_true)
        assert 0.0 < err < 0.02
        assert quat.angle_between(d.get("q_S_F", 4), q_true) < np.deg2rad(1.0)
    finally:
        d.close()


def test_fmu_state_rolls_back(fmu):
    d = Driven(fmu, instance_name="as_ideal")
    try:
        _mount(d)
        d.set("latency", [0.2])
        d.initialise(r_B_O=[-2.5, 0.0, 0.0])
        state = d.slave.getFMUstate()
        runs = []
        for _ in range(2):
            d.slave.setFMUstate(state)
            d.step(0.0, 0.2)
            d.step(0.2, 0.2)
            runs.append(d.get("r_F_S", 3) + d.get("t_image"))
        d.slave.freeFMUstate(state)
        assert runs[0] == runs[1] and runs[0][3] == 0.2
    finally:
        d.close()


def test_correlated_errors_keep_their_variance_and_correlate():
    p = _poses()
    white = IdealCameraModel(_config(seed=4))
    slow = IdealCameraModel(_config(seed=4, corr_time_s=5.0))
    r_true, _ = white.true_feature_pose(p)
    e_white = np.array([white.step(0.2 * k, p, 0.2 * k)["r_F_S"] - r_true for k in range(3000)])
    e_slow = np.array([slow.step(0.2 * k, p, 0.2 * k)["r_F_S"] - r_true for k in range(3000)])
    lag1 = lambda e: np.corrcoef(e[:-1, 2], e[1:, 2])[0, 1]  # noqa: E731
    assert abs(lag1(e_white)) < 0.08
    assert lag1(e_slow) == pytest.approx(np.exp(-0.2 / 5.0), abs=0.03)
    assert np.std(e_slow[:, 2]) == pytest.approx(np.std(e_white[:, 2]), rel=0.25)
