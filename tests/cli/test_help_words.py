"""The command line describes itself as it is: every sub-command in the module's docstring, ``orient``
not called an eCompass (it fuses with VQF when there is a gyroscope), both field models named.

Expected values: the sub-commands the parser itself holds (argparse's own tables), and the README's
description of the default method.
"""

from __future__ import annotations

import argparse
import importlib

from sensorframes.cli import parser

main = importlib.import_module("sensorframes.cli.main")  # the module (the package exports its function)


def subcommands() -> dict[str, argparse.ArgumentParser]:
    built = parser.build_parser()
    action = next(a for a in built._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_the_module_docstring_names_every_subcommand():
    names = subcommands()
    assert {"orient", "inspect", "calibrate", "report", "convert", "figures", "plot"} <= set(names)
    missing = [n for n in names if f"``{n}``" not in main.__doc__]
    assert not missing, missing


def test_orient_is_not_described_as_an_ecompass_only(capsys):
    built = parser.build_parser()
    action = next(a for a in built._actions if isinstance(a, argparse._SubParsersAction))
    helps = {c.dest: c.help for c in action._choices_actions}
    assert "eCompass orientation" not in helps["orient"] and "VQF" in helps["orient"]


def test_location_help_names_both_field_models():
    orient = subcommands()["orient"]
    location = next(a for a in orient._actions if "--location" in a.option_strings)
    assert "WMM2025" in location.help and "IGRF-14" in location.help
