"""isolate = true on an instance: its FMU runs in a host process of its own. A
segfault or a hang there becomes one message naming instance, call and time, with
a finished MCAP and a summary; the numbers are those of an in-process run, bit for
bit; foreign FMUs given with --replace run isolated unless --no-isolate."""
import signal
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from lifecycle_helpers import one_line, start, summary
from proxops.master import scenario as scenario_mod
from proxops.master.runner import run_scenario

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "conformance"))
import fmu_factory  # noqa: E402


@pytest.fixture(scope="module")
def lag_fmus(tmp_path_factory):
    """The conformance lag FMU (Real, Integer and Boolean outputs), good and hanging."""
    d = tmp_path_factory.mktemp("lag")
    good = fmu_factory.pack_fmu(d / "lag.fmu", fmu_factory.compile_binary(d / "lag.so"))
    hangs = fmu_factory.pack_fmu(d / "hangs.fmu",
                                 fmu_factory.compile_binary(d / "hang.so", ("HANG_IN_DOSTEP",)))
    return good, hangs


def _messages(out):
    with open(out / "run.mcap", "rb") as f:
        return [(c.topic, m.log_time, m.data) for _, c, m in make_reader(f).iter_messages()]


def _mixed(demo_fmus, lag, isolate, a=None):
    """CS FMI 2.0 -> CS FMI 3.0 -> ME (RK4) and the lag FMU, at three rates."""
    return {"a": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.01, "isolate": isolate,
                  "parameters": {"k": 0.7, **(a or {})}},
            "b": {"fmu": str(demo_fmus("gain", "3.0")), "step": 0.005, "isolate": isolate,
                  "parameters": {"k": 2.0}},
            "c": {"fmu": str(demo_fmus("decay", "2.0", interfaces=("cs", "me"))), "step": 0.02,
                  "interface": "me", "isolate": isolate},
            "lag": {"fmu": str(lag), "step": 0.01, "isolate": isolate}}


CONNECTIONS = ["a.y -> b.u", "b.y -> c.u", "c.y -> lag.u"]


def test_an_isolated_run_gives_the_same_numbers_bit_for_bit(tmp_path, demo_fmus, scenario_file,
                                                             lag_fmus):
    runs = {}
    for isolate in (False, True):
        path = scenario_file(_mixed(demo_fmus, lag_fmus[0], isolate), CONNECTIONS,
                             stop_time=1.0, name=f"iso_{isolate}")
        s, result = run_scenario(path, out_dir=tmp_path / str(isolate))
        assert result.error is None, result.error
        assert {n: i["isolated"] for n, i in s["instances"].items()} == dict.fromkeys(["a", "b", "c", "lag"], isolate)
        runs[isolate] = _messages(tmp_path / str(isolate))
    assert len(runs[True]) > 400
    assert runs[True] == runs[False]  # topic, log time and the JSON bytes of every value


def test_a_segfault_in_an_isolated_instance_is_one_line_a_finished_mcap_and_a_summary(
        tmp_path, demo_fmus, scenario_file, lag_fmus):
    out = tmp_path / "out"
    inst = _mixed(demo_fmus, lag_fmus[0], False, a={"crash_at": 0.5})
    inst["a"]["isolate"] = True
    path = scenario_file(inst, CONNECTIONS, stop_time=2.0, name="crash")
    proc = start(["run", path, "--out", out, "--quiet", "--no-report"])
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    line = one_line(err)
    assert line.startswith("error: instance 'a', in doStep, at t = 0.5 s: the FMU's process "
                           "died with SIGSEGV"), line
    s = summary(out)
    assert s["completed"] is False and s["reason"] == line[len("error: "):]
    assert s["sim_time_s"] == 0.5
    msgs = _messages(out)  # the indexed reader: the file was finished
    assert max(t for _, t, _ in msgs) == 500_000_000
    assert {topic for topic, _, _ in msgs} >= {"/a", "/b", "/c", "/lag"}


@pytest.mark.parametrize("how", ["call-timeout", "SIGINT"])
def test_a_hung_isolated_instance_is_ended_and_named(tmp_path, demo_fmus, scenario_file,
                                                      lag_fmus, how):
    out = tmp_path / "out"
    path = scenario_file({"a": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.001},
                          "hung": {"fmu": str(lag_fmus[1]), "step": 0.5, "isolate": True}},
                         ["a.y -> hung.u"], stop_time=1000.0, name="hang")
    args = ["run", path, "--out", out, "--quiet", "--no-report"]
    t0 = time.monotonic()
    proc = start(args + (["--call-timeout", "3"] if how == "call-timeout" else []))
    try:
        if how == "SIGINT":
            while not (out / "run.mcap").exists():
                assert time.monotonic() - t0 < 60 and proc.poll() is None
                time.sleep(0.1)
            time.sleep(2.0)  # inside the hung doStep
            proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == (1 if how == "call-timeout" else 130), err
    line = one_line(err)
    what = ("no communication point reached within 3 s (--call-timeout)" if how == "call-timeout"
            else "interrupted by SIGINT")
    assert line.startswith(f"error: instance 'hung', in doStep, at t = 0 s: {what}"), line
    assert line.endswith("so its process was ended")  # by the master, not by the watchdog
    assert summary(out)["reason"] == line[len("error: "):]
    assert _messages(out)
    assert time.monotonic() - t0 < 60


def test_foreign_fmus_given_with_replace_run_isolated_unless_no_isolate(tmp_path, demo_fmus,
                                                                         scenario_file):
    path = scenario_file({"a": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.1},
                          "b": {"fmu": str(demo_fmus("gain", "3.0")), "step": 0.1,
                                "isolate": True}}, ["a.y -> b.u"])
    other = str(demo_fmus("decay", "3.0"))

    def isolated(**overrides):
        sc = scenario_mod.load(path, overrides)
        return {n: spec.isolate for n, spec in sc.instances.items()}

    assert isolated() == {"a": False, "b": True}
    assert isolated(replaces=[f"a={other}"]) == {"a": True, "b": True}
    assert isolated(replaces=[f"a={other}"], isolate=False) == {"a": False, "b": False}
    out = tmp_path / "out"
    proc = start(["run", path, "--out", out, "--quiet", "--no-report", "--replace", f"a={other}"])
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert {n: i["isolated"] for n, i in summary(out)["instances"].items()} == {"a": True, "b": True}


def test_isolate_must_be_a_boolean(tmp_path, demo_fmus, scenario_file):
    path = scenario_file({"a": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.1,
                                "isolate": "yes"}})
    proc = start(["run", path, "--out", tmp_path / "out", "--quiet", "--no-report"])
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2
    assert "[instance.a] isolate must be true or false, got 'yes'" in one_line(err)


@pytest.mark.slow  # two short sc2-leo runs: ~30 s each under load
def test_isolated_python_units_give_the_same_numbers_in_sc2_leo(tmp_path):
    """pythonfmu units (guidance; a camera, whose frames reach the log) in host
    processes of their own: the same log, message for message."""
    runs = {}
    for isolated in ((), ("guidance", "camera_cs")):
        out = tmp_path / ("iso" if isolated else "in")
        s, result = run_scenario("sc2-leo", out_dir=out,
                                 overrides={"stop_time": 1.0, "isolated": list(isolated)})
        assert result.error is None, result.error
        assert [n for n, i in s["instances"].items() if i["isolated"]] == list(isolated)
        runs[isolated] = _messages(out)
    images = [data for topic, _, data in runs[()] if topic == "/camera_cs/image"]
    assert len(runs[()]) > 100 and len(images) >= 5  # the camera's JPEGs, 5 Hz
    assert runs[("guidance", "camera_cs")] == runs[()]


def test_an_fmu_instantiable_once_per_process_runs_twice_when_isolated(tmp_path, demo_fmus,
                                                                       scenario_file):
    once = fmu_factory.edit_model_description(
        demo_fmus("decay", "2.0"), tmp_path / "once.fmu",
        lambda root: root.find("CoSimulation").set("canBeInstantiatedOnlyOncePerProcess", "true"))

    def scenario(isolate_second):
        return scenario_file({"a": {"fmu": str(once), "step": 0.1},
                              "b": {"fmu": str(once), "step": 0.1, "isolate": isolate_second}},
                             ["a.y -> b.u"], name=f"once_{isolate_second}")

    proc = start(["run", scenario(False), "--out", tmp_path / "o1", "--quiet", "--no-report"])
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2
    assert "instance 'b': this FMU can be instantiated only once per process (isolate = true " \
           "runs an instance in a process of its own)" in one_line(err)
    s, result = run_scenario(scenario(True), out_dir=tmp_path / "o2")
    assert result.error is None and s["instances"]["b"]["isolated"]


def test_an_isolated_step_runs_while_the_other_instances_step(tmp_path, demo_fmus, scenario_file,
                                                              monkeypatch):
    """a (0.1 s steps, isolated) feeds b (0.01 s steps, in-process). b's steps that
    end before a's does read a's previous outputs, so the master sends a's doStep
    and collects its answer only where the schedule first needs it: after b's nine
    steps over [t, t + 0.09], before b's step that ends with a's (Gauss-Seidel: it
    reads a's new outputs). The log is the in-process one, message for message."""
    from proxops.master.fmu import Instance
    from proxops.master.isolation import IsolatedInstance

    events = []
    begin, finish, do_step = (IsolatedInstance.begin_step, IsolatedInstance.finish_step,
                              Instance.do_step)

    def spy_begin(self, t_s, h_s, blocks):
        events.append(("send", self.name, round(t_s, 6)))
        return begin(self, t_s, h_s, blocks)

    def spy_finish(self):
        events.append(("collect", self.name))
        return finish(self)

    def spy_step(self, t_s, h_s):
        events.append(("step", self.name, round(t_s, 6)))
        return do_step(self, t_s, h_s)

    monkeypatch.setattr(IsolatedInstance, "begin_step", spy_begin)
    monkeypatch.setattr(IsolatedInstance, "finish_step", spy_finish)
    monkeypatch.setattr(Instance, "do_step", spy_step)
    runs = {}
    for isolate in (False, True):
        inst = {"a": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.1, "isolate": isolate},
                "b": {"fmu": str(demo_fmus("gain", "2.0")), "step": 0.01}}
        path = scenario_file(inst, ["a.y -> b.u"], stop_time=0.3, name=f"overlap_{isolate}")
        events.clear()
        _, result = run_scenario(path, out_dir=tmp_path / str(isolate))
        assert result.error is None, result.error
        runs[isolate] = _messages(tmp_path / str(isolate))
    # the isolated run's schedule: a sent at 0, 0.1, 0.2; collected after b's nine steps
    sends = [k for k, e in enumerate(events) if e[0] == "send"]
    collects = [k for k, e in enumerate(events) if e[0] == "collect"]
    assert [events[k][2] for k in sends] == [0.0, 0.1, 0.2] and len(collects) == 3
    for n, (s, c) in enumerate(zip(sends, collects)):
        between = [e for e in events[s + 1:c] if e[0] == "step"]
        assert [e[2] for e in between] == [round(0.1 * n + 0.01 * k, 6) for k in range(9)], between
        assert {e[1] for e in between} == {"b"}
    assert runs[True] == runs[False] and len(runs[True]) > 30
