"""[[scene]] entries: what they turn into, and one clear line for each mistake."""
import numpy as np
import pytest

from proxops.master.errors import ScenarioError
from proxops.master.scene import FrameTree, Scene


def test_shapes_chain_and_trail_become_one_entity_per_frame():
    scene = Scene([
        {"name": "bus", "frame": "C", "box": [1.0, 2.0, 3.0], "color": "#ff8000"},
        {"name": "post", "frame": "C", "capsule": [0.1, 0.5]},
        {"chain": "arm", "parent": "C", "axes": ["z", "y"], "offsets": [0.0, 0.5, [0.0, 0.0, 0.2]],
         "angles": "plant.q", "radius": 0.05},
        {"trail": "plant.r_E_O", "frame": "O", "name": "path"},
    ])
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

    upd = SceneUpdate.FromString(scene.entities(0).encode())
    ids = [e.id for e in upd.entities]
    assert ids == ["frame C", "frame arm_1", "frame arm_2"]  # the trail joins with 2 points
    bus = [p for p in scene.primitives if p[0] == "bus"][0]
    assert bus[2] == "box" and list(bus[5]) == [1.0, 2.0, 3.0]
    assert bus[6] == pytest.approx((1.0, 128 / 255, 0.0, 1.0))
    # a capsule is a cylinder and two end spheres
    assert [p[2] for p in scene.primitives if p[0].startswith("post")] == ["cylinder", "sphere", "sphere"]
    # the chain's frames, with joint angles rotating about the declared axes
    class Values:
        def values(self, expr):
            return {ref: np.array([[np.pi / 2, 0.0]]) for ref in expr.refs}
    frames = scene.transforms(Values())
    tree = FrameTree()
    tree.update(frames + [("O", "C", [1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])])
    r_tool, _ = tree.pose("arm_tool")
    assert np.allclose(r_tool, [1.0, 0.0, 0.7])  # rotations about z, then y by 0 keep z
    r2, q2 = tree.pose("arm_2", root="arm_1")
    assert np.allclose(r2, [0, 0, 0.5]) and np.allclose(q2, [1, 0, 0, 0])


def test_sizes_can_come_from_the_system_data_by_reference(demo_fmus, scenario_file):
    from proxops.master import scenario

    path = scenario_file({"decay": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.1}},
                         extra="")
    path.write_text(path.read_text() + '\n[system.target]\nbus = [1.0, 2.0, 0.5]\n'
                    '\n[[scene]]\nname = "bus"\nframe = "T"\nbox = "${system.target.bus}"\n')
    sc = scenario.load(path)
    scene = Scene(sc.extra["scene"])
    assert list(scene.primitives[0][5]) == [1.0, 2.0, 0.5]


@pytest.mark.parametrize("entry, message", [
    ({"frame": "T", "box": [1, 1, 1], "colour": [1, 0, 0]}, r"\[\[scene\]\] 'scene_1': unknown key\(s\) \['colour'\]"),
    ({"name": "b", "box": [1, 1, 1]}, r"'b': needs frame ="),
    ({"name": "b", "frame": "T", "box": [1, 1]}, r"'b' box: needs 3 number\(s\)"),
    ({"name": "b", "frame": "T", "sphere": -1.0}, r"'b': sphere sizes must be > 0 m"),
    ({"name": "b", "frame": "T", "box": [1, 1, 1], "color": "red"}, r"'b': color must be"),
    ({"name": "b", "frame": "T", "box": [1, 1, 1], "sphere": 1.0}, r"'b': give exactly one shape"),
    ({"pinhole": "cam", "parent": "C", "width": 8, "height": 8, "fov_x": 1.0}, r"'cam': pinhole 'cam' is not an \[\[images\]\] instance"),
    ({"chain": "arm", "parent": "C", "axes": ["z", "q"], "offsets": [0, 0, 0], "angles": "p.q", "radius": 0.1},
     r"'arm': axes must be a list"),
    ({"chain": "arm", "parent": "C", "axes": ["z"], "offsets": [0.0], "angles": "p.q", "radius": 0.1},
     r"'arm': offsets needs 2 entries"),
    ({"name": "w", "frame": "T", "box": "cam.size"}, r"'w' box: 'cam.size' is not a parameter"),
    ({"name": "nothing"}, r"'nothing': says neither a shape"),
])
def test_mistakes_are_one_line_naming_the_entry(entry, message):
    with pytest.raises(ScenarioError, match=message) as err:
        Scene([entry])
    assert "\n" not in str(err.value)


class _Fmu:
    def __init__(self, params):
        self.variables = {}
        self.params = params

    def elements(self, name):
        return None


class _Node:
    def __init__(self, replaced, parameters):
        from types import SimpleNamespace
        self.spec = SimpleNamespace(parameters=parameters, map={}, replaced=replaced)
        self.instance = SimpleNamespace(fmu=_Fmu(parameters))


class _System:
    def __init__(self, **nodes):
        self.nodes, self.notes = nodes, []

    def _note(self, msg):
        self.notes.append(msg)


_PINHOLE = {"pinhole": "cam", "parent": "C", "width": 8, "height": 6, "fov_x": 1.0,
            "distortion": "cam.dist_coeffs"}


def test_a_replacement_without_the_lens_parameter_gets_no_distortion_with_a_note():
    # --replace cam=<an ideal camera>: the unit has no lens, the view is kept without one
    system = _System(cam=_Node(replaced=True, parameters={}))
    scene = Scene([_PINHOLE], [{"instance": "cam"}], system)
    assert list(scene.pinholes[0][5]) == [0.0] * 5
    assert len(system.notes) == 1 and "cam" in system.notes[0] and "dist_coeffs" in system.notes[0]
    # the unit the scenario names keeps its lens
    lens = [-0.08, 0.01, 0.0, 0.0, 0.0]
    system = _System(cam=_Node(replaced=True, parameters={"dist_coeffs": lens}))
    assert list(Scene([_PINHOLE], [{"instance": "cam"}], system).pinholes[0][5]) == lens


def test_a_parameter_missing_from_the_scenarios_own_unit_stays_an_error():
    system = _System(cam=_Node(replaced=False, parameters={}))
    with pytest.raises(ScenarioError, match=r"'cam.dist_coeffs' is not a parameter"):
        Scene([_PINHOLE], [{"instance": "cam"}], system)
    assert system.notes == []
