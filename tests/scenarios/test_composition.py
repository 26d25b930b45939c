"""The SC scenario files are composed (docs/scenario-format.md): two nominal files
on shared bases, each benchmark its nominal file with the ideal twins, the
physical data once in [system]. No simulation here."""
import textwrap

import pytest

from proxops.master.compose import compose_file, composed_with_data
from proxops.master.runner import list_scenarios

from .helpers import SCENARIOS, read


def test_bases_and_fragments_are_not_scenarios():
    names = {p.name for p in list_scenarios()}
    assert {"sc1_geo.toml", "sc2_leo.toml", "sc1_geo_ideal.toml", "sc2_leo_ideal.toml"} <= names
    assert not any(p.parent != SCENARIOS for p in list_scenarios())
    assert {p.name for p in (SCENARIOS / "base").glob("*.toml")} >= {"capture.toml", "nominal.toml",
                                                                      "ideal.toml"}


def test_one_system_value_reaches_every_instance_that_uses_it(tmp_path):
    """SC1's grasping point is written once: a scenario extending sc1_geo.toml that
    moves it moves it for the plant, both cameras and the navigation."""
    child = tmp_path / "moved.toml"
    child.write_text(textwrap.dedent(f"""
        extends = "{SCENARIOS / 'sc1_geo.toml'}"
        [system.target]
        r_G_T = [-1.4, 0.1, 0.0]
        """))
    inst = compose_file(child)["instance"]
    for name in ("plant", "camera_cs", "camera_as", "nav"):
        assert inst[name]["parameters"]["r_G_T"] == [-1.4, 0.1, 0.0], name
    assert read("sc1_geo.toml")["instance"]["nav"]["parameters"]["r_G_T"] == [-1.35, 0.0, 0.0]


def test_windows_are_events_and_timings_come_from_the_timeline():
    for name, t_grasp in (("sc1_geo.toml", 75.0), ("sc2_leo.toml", 20.0)):
        data = composed_with_data(SCENARIOS / name)
        assert data["system"]["timeline"]["t_grasp_s"] == t_grasp
        assert data["instance"]["guidance"]["parameters"]["t_grasp_s"] == t_grasp
        for spec in data["metrics"] + data["plots"] + data["requirements"]:
            assert "window" not in spec and "at" not in spec, spec["name"]
        metrics = {m["name"]: m for m in data["metrics"]}
        assert metrics["chaser_pos_err_max_m"]["until_first"].endswith(".grip")
        assert metrics["phase_b_joint_err_mean_rad"]["from_first"].endswith(".phase >= 2")
        assert metrics["phase_b_joint_err_final_rad"]["after"] == 60.0


def test_benchmark_keeps_no_sensor_and_no_stale_wiring():
    for name in ("sc1_geo_ideal.toml", "sc2_leo_ideal.toml"):
        data = read(name)
        assert set(data["instance"]) == {"plant", "thrusters", "wheels", "motors", "nav", "guidance",
                                         "control"}
        ends = {end.strip().split(".")[0] for c in data["connections"] for end in c.split("->")}
        assert ends <= set(data["instance"])
        assert "images" not in data and "monte_carlo" not in data.get("analysis", {})


@pytest.mark.parametrize("axis, w", [("x", [0.04363323129985824, 0.0, 0.0]),
                                     ("z", [0.0, 0.0, 0.04363323129985824])])
def test_third_scenario_is_sc2_with_the_tumble_axis_changed(axis, w):
    """Issue 21 point 9: a new scenario is one short file and no Python."""
    name = f"sc2_leo_tumble_{axis}.toml"
    assert len((SCENARIOS / name).read_text().splitlines()) <= 60
    new, base = read(name), read("sc2_leo.toml")
    assert new["instance"]["plant"]["parameters"].pop("w_TO_T0") == w
    assert base["instance"]["plant"]["parameters"].pop("w_TO_T0") == [0.0, 0.04363323129985824, 0.0]
    assert new["scenario"].pop("name") == f"sc2-leo-tumble-{axis}"
    assert base["scenario"].pop("name") == "sc2-leo"
    for d in (new, base):
        d["scenario"].pop("description")
        d["analysis"].pop("bench", None)
    assert new == base


@pytest.mark.parametrize("sc", ["sc1", "sc2"])
def test_the_actuators_take_the_spacecrafts_data_not_their_defaults(sc):
    """Thrust, Isp, bus size and the wheels' limits are [system] data, wired into
    the real actuators (base/nominal.toml) and the ideal thrusters (base/ideal.toml)
    for both spacecraft: no SC relies on a unit's start values (issue 21 point 2)."""
    nominal, ideal = {"sc1": ("sc1_geo.toml", "sc1_geo_ideal.toml"),
                      "sc2": ("sc2_leo.toml", "sc2_leo_ideal.toml")}[sc]
    data = composed_with_data(SCENARIOS / nominal)
    system, inst = data["system"], data["instance"]
    assert inst["thrusters"]["parameters"] == {"thrust_N": system["thrusters"]["thrust_N"],
                                               "Isp_s": system["thrusters"]["Isp_s"],
                                               "bus_size": system["chaser"]["bus_dim_m"]}
    assert inst["wheels"]["parameters"] == {k: system["wheels"][k] for k in
                                            ("torque_max_Nm", "momentum_max_Nms", "wheel_inertia_kgm2")}
    bench = read(ideal)["instance"]
    assert bench["thrusters"]["unit"] == "thrusters_ideal"
    assert bench["thrusters"]["parameters"] == {"Isp_s": system["thrusters"]["Isp_s"],
                                                "torque_arm_m": system["thrusters"]["torque_arm_m"]}
    assert "parameters" not in bench["wheels"]   # the ideal wheels take no spacecraft data
