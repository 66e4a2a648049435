"""The README tells the truth: its Python runs as written, its numbers come from their sources, its
"Command line" section names every option the commands have."""

import re
from pathlib import Path

import pytest

import exumodal
from exumodal import table1
from exumodal.cli import main
from exumodal.models import one_dof

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def section(title):
    """The text of the README's section ``## title``, up to the next ``## ``."""
    start = README.index(f"\n## {title}\n")
    end = README.find("\n## ", start + 1)
    return README[start : None if end < 0 else end]


def test_the_tours_python_runs(tmp_path, monkeypatch):
    """The tour's snippets after the model script, in order, in one namespace, from the clone's directory layout."""
    blocks = re.findall(r"```python\n(.*?)```", section("A tour"), flags=re.S)
    assert blocks[0].startswith("import exumodal\n") and "def build(mbs" in blocks[0]  # the model script itself
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    monkeypatch.chdir(tmp_path)
    namespace = {}
    with pytest.warns(exumodal.NonEquilibriumWarning):  # modal_at: the states along the transient are not equilibria
        for block in blocks[1:]:
            exec(compile(block, "README.md", "exec"), namespace)
    assert namespace["run"].agrees  # exumodal.verify, as the README calls it
    assert (tmp_path / "two_mass.rrd").is_file()


def test_fedem_range_is_computed_from_table1():
    """The paper's FEDEM periods against the closed form Eq. (26)-(28), relative."""
    errors = []
    for scenario in one_dof.TABLE1:
        frequency, _ = table1.closed_form(1.0, scenario.k, scenario.kp, scenario.c, scenario.kd)
        errors.append(abs(scenario.period_paper_s * frequency - 1.0))
    written = [f"{mantissa}e{int(exponent)}" for mantissa, exponent in (f"{e:.2e}".split("e") for e in (min(errors), max(errors)))]
    assert f"FEDEM periods are {written[0]} to {written[1]} off the closed form" in " ".join(README.split())


@pytest.mark.parametrize("command", ["table1", "modes", "verify", "frf", "sensitivity"])
def test_command_line_section_names_every_option(capsys, command):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    options = set(re.findall(r"(?<![\w-])(--[a-z][a-z-]*)", capsys.readouterr().out)) - {"--help"}
    documented = section("Command line")
    missing = [option for option in sorted(options) if f"`{option}" not in documented and f"[{option}" not in documented]
    assert not missing, f"exumodal {command}: options not in the README's Command line section: {missing}"


def run_section(title, monkeypatch):
    """Run the section's Python snippets in order in one namespace; returns it, what they printed and the first console block."""
    text = section(title)
    printed = []
    monkeypatch.setattr("builtins.print", lambda *values: printed.append(" ".join(str(v) for v in values)))
    namespace = {}
    for block in re.findall(r"```python\n(.*?)```", text, flags=re.S):
        exec(compile(block, "README.md", "exec"), namespace)
    return namespace, printed, re.findall(r"```console\n(.*?)```", text, flags=re.S)[0].strip()


def test_the_controllers_python_runs(monkeypatch):
    """The controllers section's snippets run in order in one namespace; its table is what they print."""
    namespace, printed, table = run_section("Controllers with states", monkeypatch)
    assert printed[0] == table
    assert namespace["plant"].noutputs == 2 and namespace["plant"].nstates == 2


def test_the_large_models_python_runs(monkeypatch):
    """The large-models section's snippet runs as written: sparse matrices, and the band it prints is the one shown."""
    namespace, printed, band = run_section("Large models", monkeypatch)
    assert namespace["lin"].is_sparse and len(namespace["low"]) == 10 and len(namespace["near"]) == 4
    assert printed == [band]
