"""``creepgroan presets``: listing, printing, and one-line errors with exit code 2."""

from __future__ import annotations

import pytest

from creepgroan.cli.main import main
from creepgroan.io.presets import list_presets, preset_summary, preset_text


def one_line_error(capsys) -> str:
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("error: ")
    return lines[0]


def test_presets_lists_one_line_per_preset(capsys):
    assert main(["presets"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == len(list_presets()) == 7
    for line, name in zip(lines, list_presets(), strict=True):
        info = preset_summary(name)
        assert line.split()[:3] == [name, info["type"], info["friction"]]
        assert line.endswith(info["title"])


def test_presets_list_content(capsys):
    assert main(["presets"]) == 0
    out = capsys.readouterr().out
    assert "real-brake" in out and "modal" in out
    assert "table-3.1-coulomb" in out and "coulomb" in out


@pytest.mark.parametrize("name", ["idealized-brake", "real-brake", "table-3.1-coulomb"])
def test_presets_show_prints_the_file_as_is(capsys, name):
    assert main(["presets", "show", name]) == 0
    captured = capsys.readouterr()
    assert captured.out == preset_text(name)
    assert captured.err == ""


def test_presets_show_unknown_preset(capsys):
    assert main(["presets", "show", "real-brak"]) == 2
    line = one_line_error(capsys)
    assert line.startswith('error: real-brak: unknown preset; did you mean "real-brake"?')
    assert all(name in line for name in list_presets())


def test_presets_show_without_name(capsys):
    assert main(["presets", "show"]) == 2
    assert "required: NAME" in one_line_error(capsys)


def test_presets_unknown_action(capsys):
    assert main(["presets", "list-all"]) == 2
    assert "invalid choice" in one_line_error(capsys)
