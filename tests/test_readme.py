"""README.md as a reader meets it: short, one row per command, and a tutorial whose case file is
the shipped one and whose commands print what it shows (run here; times masked)."""
import re
import shlex

import pytest

from validate.cli import COMMANDS, EXAMPLES, SHARED_OPTIONS, build_parser, main

from .conftest import ROOT

README = (ROOT / "README.md").read_text()


def table_cells(text: str) -> list[str]:
    return [c.strip() for line in text.splitlines() if line.startswith("|") and not line.startswith("| ---")
            for c in line.strip().strip("|").split("|")]


def tutorial_blocks() -> list[tuple[str, list[str]]]:
    """(command, printed lines) of every ``$ gmmval ...`` block of the tutorial."""
    lines = README.split("## Tutorial", 1)[1].split("\n## ", 1)[0].splitlines()
    out = []
    for i, line in enumerate(lines):
        if line.startswith("    $ gmmval "):
            body = []
            for nxt in lines[i + 1:]:
                if not nxt.startswith("    ") or nxt.startswith("    $ "):
                    break
                body.append(nxt[4:])
            out.append((line[6:], body))
    return out


def masked(line: str) -> str:
    """A printed line without its wall times, cache counts and round-off (residuals and singular
    values below 1e-12, which differ between CPUs)."""
    line = re.sub(r"\d+(\.\d+)?e-(1[3-9]|[2-9]\d)\b", "<eps>", line)
    line = re.sub(r"\d+(\.\d+)? m?s\b", "<t>", line)
    line = re.sub(r"\d+/\d+ in \S+", "<t>", line)
    return re.sub(r"cache \d+ read, \d+ computed", "cache <n>", line).rstrip()


def test_readme_is_short_with_a_row_per_command():
    assert len(README.encode()) <= 12_000
    table = README.split("## Commands", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in table.splitlines() if line.startswith("| `gmmval ")]
    assert sorted(re.match(r"\| `gmmval ([a-z-]+)", r).group(1) for r in rows) == sorted(COMMANDS)
    assert max(len(c.split()) for c in table_cells(table)) <= 25
    arch = (ROOT / "ARCHITECTURE.md").read_text()
    assert max(len(c.split()) for c in table_cells(arch)) <= 40


def test_tutorial_case_file_is_the_shipped_one():
    block = README.split("```toml\n", 1)[1].split("```", 1)[0]
    assert block == (ROOT / "cases" / "ftree.toml").read_text()


def test_every_command_has_at_most_ten_options_of_its_own():
    """Besides the shared options (case, --set, output, cache, progress, cluster, ROM choice:
    :data:`validate.cli.SHARED_OPTIONS`), each command has at most 10; the shared ones are spelt
    and meant alike everywhere (one --json switch, one --no-progress, one --model)."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, cmd in sub.choices.items():
        options = {s for a in cmd._actions for s in a.option_strings if s.startswith("--") and s != "--help"}
        own = options - set(SHARED_OPTIONS)
        assert len(own) <= 10, (name, sorted(own))
        for a in cmd._actions:
            if "--json" in a.option_strings:
                assert a.nargs == 0, name                  # a switch: JSON on stdout
            assert not {"--progress", "--rom", "--models", "--fe-sim", "--sweep-sim"} & set(a.option_strings), name


def test_every_help_ends_with_examples_that_parse():
    parser = build_parser()
    for name in COMMANDS:
        assert EXAMPLES[name]
        for example in EXAMPLES[name]:
            assert parser.parse_args(shlex.split(example)[1:]).command == name, example


FAST = ("modal", "fem-modal", "rom-response")


@pytest.mark.parametrize("command, printed", [b for b in tutorial_blocks() if b[0].split()[1] in FAST],
                         ids=lambda v: v.split()[1] if isinstance(v, str) else "")
def test_tutorial_command_prints_what_the_readme_shows(command, printed, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    status = main(shlex.split(command)[1:])
    out = capsys.readouterr().out.splitlines()
    assert status == 0 and [masked(x) for x in out] == [masked(x) for x in printed]


@pytest.mark.slow
@pytest.mark.parametrize("command, printed", [b for b in tutorial_blocks() if b[0].split()[1] not in FAST],
                         ids=lambda v: v.split()[1] if isinstance(v, str) else "")
def test_slow_tutorial_command_prints_what_the_readme_shows(command, printed, capsys, monkeypatch, tmp_path):
    """fe-frc and report from an empty cache, the report written to a temporary folder (whose
    page says that the case has no regression limits)."""
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("GMMVAL_CACHE", str(tmp_path / "cache"))
    argv = shlex.split(command)[1:] + (["--out", str(tmp_path)] if argv_is_report(command) else [])
    status = main(argv + ["--no-progress"])
    out = [masked(x) for x in capsys.readouterr().out.splitlines()]
    assert status == 0
    shown = [masked(x).replace("reports/", f"{tmp_path}/") for x in printed]
    assert out == shown
    if argv_is_report(command):         # the tutorial's case has no limits: the page says so, no green badge
        html = next(tmp_path.glob("*/index.html")).read_text()
        assert "the case file has no <code>[thresholds]</code>" in html and 'badge pass' not in html


def argv_is_report(command: str) -> bool:
    return command.split()[1] == "report"
