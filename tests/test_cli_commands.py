"""The command line's subcommands: --version, --help with examples, keys, insects, fit, several errors."""
import subprocess
import sys

import pytest
import yaml

from taichi_flap import __version__
from taichi_flap.cli import SUBCOMMANDS, build_parser, main


def test_version_and_top_level_help(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and __version__ in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    for command in SUBCOMMANDS:
        assert command in out, command
    assert "examples:" in out and "taichi-flap" in out


@pytest.mark.parametrize("command", ["run", "validate", "fit", "keys", "insects", "warmup"])
def test_every_help_page_has_examples(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    assert "examples:" in capsys.readouterr().out


def test_keys_and_insects(tmp_path, capsys):
    assert main(["keys", "--write", str(tmp_path / "CASES.md")]) == 0
    assert "stroke_amplitude_deg" in (tmp_path / "CASES.md").read_text()
    assert main(["insects"]) == 0
    assert "fruit_fly" in capsys.readouterr().out


def test_all_errors_printed_one_per_line(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"insect": "hawkmoth", "kinematics": {"frequency_hz": -1.0},
                                    "resolutoin": {}}))
    assert main([str(path)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) >= 5 and all(line.startswith("error: ") for line in err)
    assert any("did you mean 'resolution'" in line for line in err)


def test_console_script_is_declared():
    import tomllib
    from conftest import ROOT

    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts["taichi-flap"] == "taichi_flap.cli:main"
    assert build_parser().prog == "python -m taichi_flap"
