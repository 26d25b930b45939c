"""`proxops diff A B`: two runs compared message for message and by their summaries."""
import json
import shutil

from mcap.reader import make_reader
from mcap.writer import Writer

from proxops.master.cli import main
from proxops.master.runner import run_scenario


def _run_twice(tmp_path, demo_fmus, scenario_file):
    path = scenario_file({"a": {"fmu": str(demo_fmus("decay", "2.0")), "step": 0.1},
                          "b": {"fmu": str(demo_fmus("gain", "3.0")), "step": 0.05}},
                         ["a.y -> b.u"], stop_time=1.0)
    for name in ("A", "B"):
        run_scenario(path, out_dir=tmp_path / name)
    return tmp_path / "A", tmp_path / "B"


def _rewrite(src, dst, change):
    """Copy an MCAP, passing each (topic, index, payload) through change() (None: drop it)."""
    with open(src, "rb") as f, open(dst, "wb") as g:
        reader, writer = make_reader(f), Writer(g)
        writer.start()
        ids, seen = {}, {}
        for schema, channel, msg in reader.iter_messages(log_time_order=False):
            if channel.topic not in ids:
                sid = writer.register_schema(schema.name, schema.encoding, schema.data)
                ids[channel.topic] = writer.register_channel(channel.topic,
                                                             channel.message_encoding, sid)
            k = seen[channel.topic] = seen.get(channel.topic, -1) + 1
            data = change(channel.topic, k, msg.data)
            if data is not None:
                writer.add_message(ids[channel.topic], log_time=msg.log_time, data=data,
                                   publish_time=msg.publish_time)
        writer.finish()


def test_two_runs_of_one_scenario_are_identical(tmp_path, demo_fmus, scenario_file, capsys):
    a, b = _run_twice(tmp_path, demo_fmus, scenario_file)
    assert main(["diff", str(a), str(b)]) == 0
    assert "identical" in capsys.readouterr().out
    assert main(["diff", str(a / "run.mcap"), str(b / "run.mcap")]) == 0


def test_one_changed_payload_is_named_by_topic_and_field(tmp_path, demo_fmus, scenario_file,
                                                          capsys):
    a, b = _run_twice(tmp_path, demo_fmus, scenario_file)

    def nudge(topic, k, data):
        if topic != "/b" or k != 7:
            return data
        msg = json.loads(data)
        msg["y"] *= 1 + 1e-15
        return json.dumps(msg).encode()

    _rewrite(a / "run.mcap", tmp_path / "changed.mcap", nudge)
    _rewrite(a / "run.mcap", tmp_path / "copy.mcap", lambda topic, k, data: data)
    assert main(["diff", str(tmp_path / "copy.mcap"), str(b / "run.mcap")]) == 0
    capsys.readouterr()
    assert main(["diff", str(tmp_path / "changed.mcap"), str(b / "run.mcap")]) == 1
    out = capsys.readouterr().out
    lines = [ln for ln in out.splitlines() if ln.startswith("/")]
    assert len(lines) == 1 and lines[0].startswith("/b:")
    assert "first difference at message 7" in lines[0] and "fields y:" in lines[0]


def test_a_missing_message_and_a_changed_metric_are_differences(tmp_path, demo_fmus,
                                                                 scenario_file, capsys):
    a, b = _run_twice(tmp_path, demo_fmus, scenario_file)
    c = tmp_path / "C"
    shutil.copytree(b, c)
    summary = json.loads((c / "summary.json").read_text())
    summary["sim_time_s"] += 0.5
    (c / "summary.json").write_text(json.dumps(summary))
    assert main(["diff", str(a), str(c)]) == 1
    assert "summary sim_time_s: 1.0 vs 1.5" in capsys.readouterr().out

    with open(a / "run.mcap", "rb") as f:
        n_a = sum(1 for _, ch, _ in make_reader(f).iter_messages() if ch.topic == "/a")
    _rewrite(a / "run.mcap", tmp_path / "short.mcap",  # the last /a message left out
             lambda topic, k, data: None if topic == "/a" and k == n_a - 1 else data)
    assert main(["diff", str(a / "run.mcap"), str(tmp_path / "short.mcap")]) == 1
    out = capsys.readouterr().out
    assert f"/a: {n_a} vs {n_a - 1} messages; identical for the first {n_a - 1}" in out


def test_a_missing_run_is_one_line(tmp_path, capsys):
    assert main(["diff", str(tmp_path / "nope"), str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "nope" in err and len(err.strip().splitlines()) == 1


def test_an_unfinished_mcap_is_one_line_naming_the_file(tmp_path, demo_fmus, scenario_file,
                                                        capsys):
    a, b = _run_twice(tmp_path, demo_fmus, scenario_file)
    data = (a / "run.mcap").read_bytes()
    for cut in (len(data) // 2, len(data) - 10, 30):  # mid-chunk, in the footer, in the header
        cut_file = tmp_path / f"cut{cut}.mcap"
        cut_file.write_bytes(data[:cut])
        assert main(["diff", str(cut_file), str(b / "run.mcap")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and str(cut_file) in err[0] and "not a complete MCAP" in err[0], err
