"""Scenario composition (master/compose.py): extends chains, merge rules, remove,
[system] data and ${...} references, on toy scenarios of the demo FMUs."""
import json
import subprocess
import sys
import textwrap

import pytest

from proxops.master import scenario as scenario_mod
from proxops.master.compose import compose_file, composed_with_data
from proxops.master.errors import ScenarioError
from proxops.master.report import postprocess
from proxops.master.runner import run_scenario


def write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text))
    return path


@pytest.fixture
def demo_base(tmp_path, demo_fmus):
    decay, gain = demo_fmus("decay", "2.0"), demo_fmus("gain", "2.0")
    write(tmp_path / "base" / "loop.toml", f"""
        connections = ["decay.y -> gain.u", "gain.y -> decay.u"]

        [scenario]
        name = "loop"
        stop_time = 2.0
        order = ["decay", "gain"]

        [system.loop]
        k_decay = 0.8
        k_gain = -0.5
        x0 = [1.0]

        [instance.decay]
        fmu = "{decay}"
        step = 0.1
        parameters = {{ k = "${{system.loop.k_decay}}", x0 = 1.0 }}

        [instance.gain]
        fmu = "{gain}"
        step = 0.1
        parameters = {{ k = "${{system.loop.k_gain}}" }}

        [[metrics]]
        name = "y_final"
        signal = "decay.y"
        reduce = "final"
        unit = "1"

        [[metrics]]
        name = "y_max"
        signal = "decay.y"
        reduce = "max"
        """)
    return tmp_path


def test_extends_merges_tables_and_expands_references(demo_base):
    child = write(demo_base / "child.toml", """
        extends = "base/loop.toml"

        [scenario]
        name = "child"

        [system.loop]
        k_gain = -0.25
        """)
    data = compose_file(child)
    assert "system" not in data and "extends" not in data
    assert data["scenario"] == {"name": "child", "stop_time": 2.0, "order": ["decay", "gain"]}
    # the base's instance refers to the data the child changed
    assert data["instance"]["gain"]["parameters"] == {"k": -0.25}
    assert data["instance"]["decay"]["parameters"]["k"] == 0.8
    assert isinstance(data["instance"]["decay"]["parameters"]["k"], float)
    assert composed_with_data(child)["system"]["loop"]["k_gain"] == -0.25


def test_reference_keeps_type_of_arrays_tables_and_booleans(tmp_path):
    f = write(tmp_path / "s.toml", """
        [system.a]
        v = [1.0, 2.0, 3.0]
        flag = true
        n = 3
        t = { x = 1.5, y = [0, 1] }
        alias = "${system.a.v}"

        [scenario]
        stop_time = 1.0
        [instance.x]
        fmu = "x.fmu"
        step = 0.1
        parameters = { v = "${system.a.alias}", flag = "${system.a.flag}", n = "${system.a.n}", t = "${system.a.t}", s = "plain text" }
        """)
    p = compose_file(f)["instance"]["x"]["parameters"]
    assert p == {"v": [1.0, 2.0, 3.0], "flag": True, "n": 3, "t": {"x": 1.5, "y": [0, 1]},
                 "s": "plain text"}
    assert type(p["n"]) is int and type(p["flag"]) is bool


def test_path_through_a_reference_to_a_table(tmp_path):
    f = write(tmp_path / "s.toml", """
        [system.layouts.a]
        kind = "one"
        rows = [1.0, 2.0]
        [system.cameras.x]
        layout = "${system.layouts.a}"
        [system.cameras.y]
        layout = "${system.cameras.x.layout}"
        [scenario]
        stop_time = 1.0
        [instance.x]
        fmu = "x.fmu"
        step = 0.1
        parameters = { kind = "${system.cameras.y.layout.kind}", r = "${system.cameras.x.layout.rows[1]}" }
        """)
    assert compose_file(f)["instance"]["x"]["parameters"] == {"kind": "one", "r": 2.0}
    bad = write(tmp_path / "b.toml", f.read_text().replace("layout.kind", "layout.nothing"))
    with pytest.raises(ScenarioError, match="nothing at 'system.cameras.y.layout.nothing'"):
        compose_file(bad)


def test_reference_to_one_element_of_an_array(tmp_path):
    f = write(tmp_path / "s.toml", """
        [system.arm]
        lengths_m = [0.19, 0.8, 0.21]
        [scenario]
        stop_time = 1.0
        [instance.x]
        fmu = "x.fmu"
        step = 0.1
        parameters = { offsets = [0.0, "${system.arm.lengths_m[0]}", "${system.arm.lengths_m[2]}"] }
        """)
    assert compose_file(f)["instance"]["x"]["parameters"]["offsets"] == [0.0, 0.19, 0.21]


def test_arrays_of_tables_merge_by_name_and_connections_by_destination(demo_base):
    child = write(demo_base / "child.toml", """
        extends = "base/loop.toml"
        connections = ["decay.y -> gain.u", "decay.x -> gain.u2"]

        [[metrics]]
        name = "y_final"
        unit = "-"

        [[metrics]]
        name = "y_min"
        signal = "decay.y"
        reduce = "min"
        """)
    data = compose_file(child)
    assert [m["name"] for m in data["metrics"]] == ["y_final", "y_max", "y_min"]
    assert data["metrics"][0] == {"name": "y_final", "signal": "decay.y", "reduce": "final",
                                  "unit": "-"}
    # same destination replaces in place, a new one is appended
    assert data["connections"] == ["decay.y -> gain.u", "gain.y -> decay.u", "decay.x -> gain.u2"]


def test_remove_entries_keys_connections_and_instances(demo_base):
    child = write(demo_base / "child.toml", """
        extends = "base/loop.toml"
        remove = ["metrics[y_max]", "instance.decay.parameters.x0", "connections[decay.*]"]
        """)
    data = compose_file(child)
    assert [m["name"] for m in data["metrics"]] == ["y_final"]
    assert data["instance"]["decay"]["parameters"] == {"k": 0.8}
    assert data["connections"] == ["decay.y -> gain.u"]
    gone = write(demo_base / "gone.toml", """
        extends = "base/loop.toml"
        remove = ["instance.gain"]
        """)
    data = compose_file(gone)
    assert set(data["instance"]) == {"decay"}
    assert data["connections"] == [] and data["scenario"]["order"] == ["decay"]


def test_chain_of_three_and_fragments_in_order(demo_base):
    write(demo_base / "frag" / "slow.toml", """
        [instance.gain]
        step = 0.2
        """)
    mid = write(demo_base / "mid.toml", """
        extends = ["base/loop.toml", "frag/slow.toml"]
        [scenario]
        stop_time = 3.0
        """)
    top = write(demo_base / "deep" / "top.toml", """
        extends = "../mid.toml"
        [instance.gain]
        step = 0.3
        """)
    assert compose_file(mid)["instance"]["gain"]["step"] == 0.2
    data = compose_file(top)
    assert data["instance"]["gain"]["step"] == 0.3 and data["scenario"]["stop_time"] == 3.0
    # relative fmu paths are still read relative to the scenario that is run
    sc = scenario_mod.load(top)
    assert sc.stop_ticks == 3_000_000_000 and sc.instances["gain"].parameters == {"k": -0.5}


def test_cycle_is_refused_naming_the_files(tmp_path):
    write(tmp_path / "a.toml", 'extends = "b.toml"\n')
    write(tmp_path / "b.toml", 'extends = "c.toml"\n')
    write(tmp_path / "c.toml", 'extends = "a.toml"\n')
    with pytest.raises(ScenarioError) as err:
        compose_file(tmp_path / "a.toml")
    msg = str(err.value)
    assert "\n" not in msg
    assert "extends cycle: a.toml -> b.toml -> c.toml -> a.toml" in msg


@pytest.mark.parametrize("text, expect", [
    ('[instance.x]\nparameters = { m = "${system.chaser.mass}" }\n',
     "key 'instance.x.parameters.m': unknown reference ${system.chaser.mass} (nothing at 'system')"),
    ('[system]\na = "${system.b}"\nb = "${system.a}"\n',
     "reference cycle"),
    ('[instance.x]\nparameters = { m = "mass ${system.m}" }\n',
     "a reference must be the whole value"),
    ('[system]\nv = [1.0, 2.0]\n[instance.x]\nparameters = { m = "${system.v[2]}" }\n',
     "key 'instance.x.parameters.m': ${system.v[2]}: 'system.v' has 2 elements (from 0)"),
    ('[system]\nv = 1.0\n[instance.x]\nparameters = { m = "${system.v[0]}" }\n',
     "${system.v[0]}: 'system.v' is not an array"),
    ('extends = "nowhere.toml"\n', "extends 'nowhere.toml': file not found"),
    ('remove = ["metrics[none]"]\n', "remove 'metrics[none]': nothing at 'metrics[none]'"),
])
def test_bad_composition_is_one_line_naming_file_and_key(tmp_path, text, expect):
    write(tmp_path / "base.toml", "[scenario]\nstop_time = 1.0\n[[metrics]]\nname = 'm'\n")
    f = write(tmp_path / "bad.toml", text)
    with pytest.raises(ScenarioError) as err:
        compose_file(f)
    msg = str(err.value)
    assert "\n" not in msg and expect in msg and "bad.toml" in msg


def test_unknown_reference_names_the_file_that_wrote_it(demo_base):
    # the base's parameter refers to data the child removed: the base is named
    child = write(demo_base / "child.toml", """
        extends = "base/loop.toml"
        remove = ["system.loop.k_gain"]
        """)
    with pytest.raises(ScenarioError) as err:
        compose_file(child)
    assert "loop.toml" in str(err.value) and "instance.gain.parameters.k" in str(err.value)


def test_cli_prints_one_line_for_a_bad_reference(tmp_path):
    f = write(tmp_path / "bad.toml", """
        [scenario]
        stop_time = 1.0
        [instance.x]
        unit = "demo_decay"
        step = 0.1
        parameters = { k = "${system.nope}" }
        """)
    res = subprocess.run([sys.executable, "-m", "proxops.master.cli", "run", str(f),
                          "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert res.returncode != 0
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "unknown reference ${system.nope}" in lines[0], res.stderr
    assert "Traceback" not in res.stderr


def test_composed_scenario_runs_like_the_flat_one(demo_base, tmp_path):
    """The same system written flat and as base + child gives identical metrics."""
    child = write(demo_base / "child.toml", """
        extends = "base/loop.toml"
        [system.loop]
        k_gain = -0.25
        """)
    flat = write(demo_base / "flat.toml", (demo_base / "base" / "loop.toml").read_text()
                 .replace('"${system.loop.k_decay}"', "0.8")
                 .replace('"${system.loop.k_gain}"', "-0.25"))
    flat.write_text("\n".join(ln for ln in flat.read_text().splitlines()
                              if not ln.startswith(("[system", "k_decay", "k_gain", "x0 = ["))))
    out = {}
    for f in (child, flat, demo_base / "base" / "loop.toml"):
        summary, result = run_scenario(f, out_dir=tmp_path / f.stem, post=postprocess)
        assert result.error is None, result.error
        out[f.stem] = json.loads((tmp_path / f.stem / "summary.json").read_text())["metrics"]
    assert out["child"] == out["flat"]
    # and the child's one data change did change the run (base: k_gain = -0.5)
    assert isinstance(out["child"]["y_final"], float)
    assert out["child"]["y_final"] != out["loop"]["y_final"]
