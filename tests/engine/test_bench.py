"""The benchmark commands run and report consistent figures (no speed is asserted:
speed goals live in the benchmarks, not in tests)."""
import pytest

from proxops.master.bench import bench_scaling


@pytest.mark.slow  # a dozen runs and two small campaigns: ~15 s
def test_scaling_figures_are_reported(demo_fmus):
    demo_fmus("decay", "2.0")  # built, so the demo scenario's units exist
    res = bench_scaling("demo", stops=[2.0, 4.0], intervals=[0.5, 0.1], n_runs=2)
    assert [r["sim_time_s"] for r in res["cost_vs_sim_time"]] == [2.0, 4.0]
    assert all(r["wall_time_s"] > 0 for r in res["cost_vs_sim_time"])
    sizes = [r["mcap_bytes"] for r in res["cost_vs_recording_interval"]]
    assert sizes[1] > sizes[0]  # recording 5x as often writes more
    tp = res["campaign_throughput"]
    assert tp[1]["failed"] == 0 and tp[2]["failed"] == 0 and tp[2]["runs_per_hour"] > 0
    assert res["scaling_efficiency_2_workers"] > 0


def test_bench_scenarios_come_from_the_scenarios_not_the_master(tmp_path, monkeypatch, demo_fmus):
    """`bench all` times the variants each scenario declares in [analysis.bench]."""
    from proxops.master import bench, runner

    demo_fmus("decay", "2.0")
    base = (runner.REPO_SCENARIOS / "demo.toml").read_text()
    (tmp_path / "a.toml").write_text(base.replace('name = "demo"', 'name = "bench-a"') + """
[analysis.bench]
variants = { as_written = [], slower = ["gain=demo_decay"] }
repeat = 1
quick_stop_time = 1.0
scaling = true
""")
    (tmp_path / "b.toml").write_text(base.replace('name = "demo"', 'name = "bench-b"'))
    monkeypatch.setattr(runner, "REPO_SCENARIOS", tmp_path)
    declared = bench.declared_benches()
    assert list(declared) == ["bench-a"]
    assert declared["bench-a"]["variants"] == {"as_written": [], "slower": ["gain=demo_decay"]}
    assert declared["bench-a"]["scaling"] and not declared["bench-a"]["campaign"]
    assert declared["bench-a"]["path"] == str(tmp_path / "a.toml")
    res = bench.bench_scenario(str(tmp_path / "a.toml"), 1, 1.0,
                               replaces=declared["bench-a"]["variants"]["slower"])
    assert res["overrides"]["replaces"] == ["gain=demo_decay"] and res["sim_time_s"] == 1.0
    try:
        bench._pick(declared, "campaign")
    except SystemExit as exc:
        assert "campaign = true" in str(exc)
    else:
        raise AssertionError("no scenario declares campaign = true: bench campaign needs a name")


def _fake_scenario(rtf, shares, master_s, stepping_s=10.0, identical=None):
    return {"real_time_factor": rtf, "sim_time_s": 20.0, "wall_time_s": 20.0 / rtf,
            "stepping_s": stepping_s, "fmu_time_s": {n: f * stepping_s for n, f in shares.items()},
            "master_and_recording_s": master_s, "master_share_of_stepping": master_s / stepping_s,
            "repeat_identical": identical}


def test_the_goals_table_says_met_or_the_measured_reason_of_a_miss(tmp_path):
    """`bench all`'s goals table on a fake measurement: each goal against its
    figure, the top units of the profile as the reason of a miss."""
    from proxops.master import bench
    from proxops.master.errors import ScenarioError

    variants = {"vision": [], "ideal": ["cam=cam_ideal"], "other": []}
    goals = bench._goals_settings(
        {"real_time_factor": {"vision": 10, "ideal": 25, "other": 1},
         "master_share": 0.05, "campaign": {"runs": 100, "workers": 2, "minutes": 15}},
        variants, tmp_path / "s.toml")
    assert goals["campaign"] == {"runs": 100, "workers": 2, "minutes": 15.0, "measured_runs": 4}
    declared = {"s": {"variants": variants, "goals": goals}}
    res = {"scenarios": {
        "s vision": _fake_scenario(12.5, {"nav": 0.5, "cam": 0.3, "plant": 0.1}, 0.4, identical=True),
        "s ideal": _fake_scenario(4.0, {"nav": 0.6, "cam": 0.05, "plant": 0.2}, 0.1, identical=False)},
        "campaigns": {"s": {"runs": 100, "workers": 2, "measured_runs": 4, "wall_time_s": 60.0,
                            "failed": 0, "estimate_minutes": 25.0, "scaled_from_stop_time": False,
                            "stop_time_s": None}}}
    rows = {r["figure"]: r for r in bench.goals_table(res, declared)}
    assert rows["s vision: real-time factor"]["met"] and rows["s vision: real-time factor"]["reason"] == ""
    miss = rows["s ideal: real-time factor"]
    assert not miss["met"] and miss["measured"] == "4.00" and miss["goal"] == ">= 25"
    # the reason is the profile, largest share first
    assert miss["reason"].endswith("top of the profile: nav 60 %, plant 20 %, cam 5 %"), miss["reason"]
    assert not rows["s other: real-time factor"]["met"]
    assert rows["s other: real-time factor"]["measured"] == "not measured"
    assert rows["s other: real-time factor"]["reason"] == "no measurement of this variant"
    res["failed"] = {"s other": "error: the variant stopped before time zero"}  # its own reason
    other = next(r for r in bench.goals_table(res, declared)
                 if r["figure"] == "s other: real-time factor")
    assert other["reason"] == "error: the variant stopped before time zero"
    del res["failed"]
    share = rows["s vision: master + recording share of stepping"]
    assert share["measured"] == "4.0 %" and share["met"]
    mc = rows["s: 100-run Monte Carlo, 2 local workers"]
    assert mc["measured"] == "25.0 min" and not mc["met"] and "4 runs timed (60 s)" in mc["reason"]
    assert rows["s vision: the same run twice"]["met"]
    assert not rows["s ideal: the same run twice"]["met"]
    # a campaign that estimates well but has a failed run is not met
    res["campaigns"]["s"].update(estimate_minutes=10.0, failed=1)
    rows = {r["figure"]: r for r in bench.goals_table(res, declared)}
    assert not rows["s: 100-run Monte Carlo, 2 local workers"]["met"]
    md = bench.format_goals(bench.goals_table(res, declared), markdown=True).splitlines()
    assert md[0] == "| figure | measured | goal | met | reason of a miss |"
    assert len(md) == 2 + len(rows) and sum("| MISS |" in line for line in md) == 4
    with pytest.raises(ScenarioError, match=r"real_time_factor must map a declared variant"):
        bench._goals_settings({"real_time_factor": {"visoin": 10}}, variants, tmp_path / "s.toml")
    with pytest.raises(ScenarioError, match=r"unknown key 'rtf'"):
        bench._goals_settings({"rtf": 1}, variants, tmp_path / "s.toml")
    with pytest.raises(ScenarioError, match=r"master_share must be a number > 0"):
        bench._goals_settings({"master_share": "5 %"}, variants, tmp_path / "s.toml")


def test_bench_all_goals_only_measures_what_the_table_needs(tmp_path, monkeypatch, demo_fmus,
                                                              capsys):
    """`bench all --quick --goals-only --markdown` on the demo: the declared
    variants and the campaign estimate measured, the table and the profiles
    written as Markdown."""
    from proxops.master import bench, cli, runner

    demo_fmus("decay", "2.0")
    base = (runner.REPO_SCENARIOS / "demo.toml").read_text()
    (tmp_path / "a.toml").write_text(base.replace('name = "demo"', 'name = "bench-a"') + """
[analysis.bench]
variants = { as_written = [] }
repeat = 1
quick_stop_time = 0.5

[analysis.bench.goals]
real_time_factor = { as_written = 1e9 }
campaign = { runs = 10, workers = 1, minutes = 1e6, measured_runs = 2 }
""")
    monkeypatch.setattr(runner, "REPO_SCENARIOS", tmp_path)
    md = tmp_path / "bench.md"
    assert cli.main(["bench", "all", "--quick", "--goals-only", "--markdown", str(md)]) == 0
    printed = capsys.readouterr().out
    assert "master overhead" not in printed and "MISS" in printed
    text = md.read_text()
    assert "| bench-a as_written: real-time factor |" in text and "| MISS |" in text
    assert "| bench-a: 10-run Monte Carlo, 1 local workers |" in text
    campaign_row = next(line for line in text.splitlines() if "Monte Carlo" in line)
    assert "| met |" in campaign_row and "scaled from runs cut at 0.5 s" not in campaign_row
    assert "| bench-a as_written |" in text and "cores" in text.splitlines()[0]


def test_a_bench_table_under_its_old_name_is_refused_in_one_line(tmp_path):
    """[analysis.bench.targets] was renamed [analysis.bench.goals]: a file still
    using it stops at load with one line naming the file, the table and the key to
    use, instead of benchmarking without its goals."""
    from proxops.master import runner, scenario
    from proxops.master.errors import ScenarioError

    base = (runner.REPO_SCENARIOS / "demo.toml").read_text()
    old = tmp_path / "old.toml"
    old.write_text(base + "\n[analysis.bench]\nvariants = { as_written = [] }\n\n"
                          "[analysis.bench.targets]\nmaster_share = 0.05\n")
    with pytest.raises(ScenarioError) as exc:
        scenario.load(old)
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(str(old))
    assert "unknown key 'targets' in [analysis.bench]" in msg and "goals" in msg
    # the same file with the new name loads, its goal read
    new = tmp_path / "new.toml"
    new.write_text(old.read_text().replace("[analysis.bench.targets]", "[analysis.bench.goals]"))
    from proxops.master import bench
    settings = bench._bench_settings(scenario.load(new).extra["analysis"]["bench"], new)
    assert settings["goals"] == {"real_time_factor": {}, "master_share": 0.05}


def test_the_cli_hands_bench_plain_arguments(monkeypatch):
    """cli.py unpacks the namespace; bench.main takes plain keyword arguments."""
    from proxops.master import bench, cli

    seen = {}

    def fake_bench_scenario(*args):
        seen["args"] = args
        return {"benchmark": "x", "sim_time_s": 1.0, "runs": 1, "real_time_factor": 1.0,
                "machine": {"cpu": "c", "cores": 1, "python": "3", "load_average_1min": 0.0},
                "wall_time_s": 1.0, "init_s": 0.0, "fmu_time_s": {}, "stepping_s": 1.0,
                "master_and_recording_s": 0.0, "master_share_of_stepping": 0.0}

    monkeypatch.setattr(bench, "bench_scenario", fake_bench_scenario)
    assert cli.main(["bench", "scenario", "demo", "--repeat", "2", "--stop-time", "0.5",
                     "--set", "decay.k=0.1", "--replace", "gain=demo_decay",
                     "--isolate-instance", "gain"]) == 0
    assert seen["args"] == ("demo", 2, 0.5, ["decay.k=0.1"], ["gain=demo_decay"], ["gain"])
    with pytest.raises(SystemExit, match="proxops bench scenario NAME"):
        bench.main("scenario")
