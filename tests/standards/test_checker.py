"""The checker on valid FMUs of other shapes than our units: each false positive
and miss from issue 16, on a copy of one of our small valid C FMUs, with a
control that shows the rule still fires where it should."""
import subprocess
import sys

import pytest

import fmus
from proxops.master.conformance import check_fmu
from proxops.master.errors import ProxopsError
from proxops.master.runner import run_scenario


def rules(report, severity=None):
    return {f.rule for f in report.findings if severity is None or f.severity == severity}


def test_the_small_fmus_are_valid(std_fmus):
    for fmu in (std_fmus("bouncing_ball", fmi3=False), std_fmus("bouncing_ball", fmi3=True),
                std_fmus("arrays"), std_fmus("stair")):
        report = check_fmu(fmu)
        assert report.passed and not rules(report, "warning"), (fmu, report.findings)


def test_scheduled_execution_is_unsupported_not_invalid(std_fmus, tmp_path):
    report = check_fmu(std_fmus("clocks"))
    assert report.passed, report.findings
    assert "DYN-LOAD" not in rules(report)
    assert "MD-MS-INITIAL-UNKNOWNS" not in rules(report)  # count is clocked: no initial unknown
    unsupported = [f for f in report.findings if f.rule == "MASTER-UNSUPPORTED"]
    assert unsupported and "not supported by this master" in unsupported[0].message
    # control: the same output without clocks="1" must be an initial unknown
    unclocked = fmus.variant(std_fmus("clocks"), tmp_path / "unclocked.fmu",
                             lambda md: md.replace(' clocks="1"', ""))
    assert "MD-MS-INITIAL-UNKNOWNS" in rules(check_fmu(unclocked), "error")


def test_scheduled_execution_refused_at_load_in_one_line(std_fmus, scenario_file, tmp_path):
    path = scenario_file({"c": {"fmu": str(std_fmus("clocks")), "step": 0.1}}, stop_time=1.0)
    with pytest.raises(ProxopsError) as err:
        run_scenario(path, out_dir=tmp_path / "o")
    text = str(err.value)
    assert "\n" not in text and "Clocks3.fmu" in text and "instance 'c'" in text
    assert "Scheduled Execution" in text and "not supported by this master" in text


def test_parameter_dependency_is_a_known_in_fmi3(std_fmus, tmp_path):
    """der(v) = -g: FMI 3.0 lets the dependency name the parameter g; FMI 2.0 does not."""
    ball3 = fmus.variant(std_fmus("bouncing_ball", fmi3=True), tmp_path / "b3.fmu", lambda md: md.replace(
        '<ContinuousStateDerivative valueReference="4" dependencies=""/>',
        '<ContinuousStateDerivative valueReference="4" dependencies="5"/>'))
    report = check_fmu(ball3)
    assert report.passed and "MD-MS-DEPENDENCY" not in rules(report), report.findings
    ball2 = fmus.variant(std_fmus("bouncing_ball", fmi3=False), tmp_path / "b2.fmu", lambda md: md.replace(
        '<Unknown index="4" dependencies=""/>', '<Unknown index="4" dependencies="5"/>'))
    assert "MD-MS-DEPENDENCY" in rules(check_fmu(ball2), "warning")


def test_large_step_refused_with_discard_is_not_a_warning(std_fmus):
    report = check_fmu(std_fmus("stair"))
    large = [f for f in report.findings if f.rule == "DYN-STEP-LARGE"]
    assert large and all(f.severity == "info" for f in large)
    assert "refused with Discard" in large[0].message


def test_identical_duplicate_members_are_a_warning(std_fmus, tmp_path, scenario_file):
    src = std_fmus("bouncing_ball", fmi3=False)
    import zipfile
    source = zipfile.ZipFile(src).read("sources/model.c")
    same = fmus.variant(src, tmp_path / "same.fmu", extra={"sources/model.c": source})
    report = check_fmu(same)
    dup = [f for f in report.findings if f.rule == "ARCH-DUPLICATE"]
    assert report.passed and dup and dup[0].severity == "warning", report.findings
    path = scenario_file({"b": {"fmu": str(same), "step": 0.1}}, stop_time=0.5)
    _, result = run_scenario(path, out_dir=tmp_path / "o")  # and the master runs it
    assert result.completed, result.error
    different = fmus.variant(src, tmp_path / "diff.fmu", extra={"sources/model.c": b"x"})
    assert "ARCH-DUPLICATE" in rules(check_fmu(different), "error")


def test_undefined_display_unit_on_an_fmi3_alias_is_an_error(std_fmus, tmp_path):
    def alias(display_units):
        def edit(md):
            md = md.replace('<BaseUnit m="1"/>', f'<BaseUnit m="1"/>{display_units}')  # unit "m" only
            return md.replace('initial="exact" unit="m" start="1.0"/>',
                              'initial="exact" unit="m" start="1.0"><Alias name="h_ft" displayUnit="ft"/>'
                              '</Float64>')
        return edit
    bad = fmus.variant(std_fmus("bouncing_ball", fmi3=True), tmp_path / "bad.fmu", alias(""))
    found = [f for f in check_fmu(bad).findings if f.rule == "MD-UNIT-UNDEFINED"]
    assert found and "h_ft" in found[0].message and "'ft'" in found[0].message
    good = fmus.variant(std_fmus("bouncing_ball", fmi3=True), tmp_path / "good.fmu",
                        alias('<DisplayUnit name="ft" factor="3.280839895"/>'))
    assert "MD-UNIT-UNDEFINED" not in rules(check_fmu(good))


def test_fmi2_constant_aliased_to_a_tunable_parameter_is_an_error(std_fmus, tmp_path):
    def edit(md):
        return md.replace("</ModelVariables>",
                          '<ScalarVariable name="e_const" valueReference="6" causality="local" '
                          'variability="constant"><Real start="0.7" unit="1"/></ScalarVariable>'
                          "</ModelVariables>")
    aliased = fmus.variant(std_fmus("bouncing_ball", fmi3=False), tmp_path / "alias.fmu", edit)
    found = [f for f in check_fmu(aliased).findings if f.rule == "MD-ALIAS"]
    assert found and found[0].severity == "error" and "constant" in found[0].message


def test_info_shows_interfaces_structural_parameters_and_sizes(std_fmus, demo_fmus, tmp_path):
    def info(path):
        return subprocess.run([sys.executable, "-m", "proxops.master.cli", "info", str(path)],
                              capture_output=True, text=True)
    both = info(demo_fmus("decay", "2.0", interfaces=("cs", "me")))
    assert both.returncode == 0 and "CS+ME" in both.stdout.splitlines()[0]
    arrays = info(std_fmus("arrays"))
    assert "structural UInt64   n" in arrays.stdout and "u[n=3]" in arrays.stdout
    clocks = info(std_fmus("clocks"))
    assert clocks.returncode == 0 and "SE" in clocks.stdout and "not supported" in clocks.stdout
    # the safe-archive checks apply: a member path escaping the archive is refused
    evil = fmus.variant(std_fmus("stair"), tmp_path / "evil.fmu", extra={"../evil.txt": b"x"})
    refused = info(evil)
    assert refused.returncode != 0 and "ARCH-PATH" in (refused.stdout + refused.stderr)
    assert "Traceback" not in refused.stderr
