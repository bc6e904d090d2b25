"""Tests of ``sensorframes.log.given``: the facts a user states about a log, declared once, checked once.

Expected values: the declaration read back from the parser argparse built and from ``inspect``'s view of
``read_log``; places and dates written out by hand (a latitude beyond the pole, WMM's altitude range).
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import re

import pytest
from logtools import run_cli

import sensorframes as sf
from sensorframes.cli import commands
from sensorframes.cli.main import build_parser
from sensorframes.log.conventions import Given
from sensorframes.log.given import GIVEN_FACTS, given_facts
from sensorframes.log.settle import Unsettled

SAMPLE = commands.sample_path()


def test_the_declaration_is_given_s_fields():
    assert [f.name for f in GIVEN_FACTS] == [f.name for f in dataclasses.fields(Given)]


def test_read_log_has_every_keyword_and_no_var_keyword():
    params = inspect.signature(sf.read_log).parameters
    assert not any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())
    keywords = [n for n, p in params.items() if p.kind is inspect.Parameter.KEYWORD_ONLY]
    assert keywords == [f.name for f in GIVEN_FACTS] + ["delimiter"]
    doc = sf.read_log.__doc__
    for fact in GIVEN_FACTS:  # each keyword with its meaning, in Python's words
        assert f"\n    {fact.name} : " in doc, fact.name
        first = fact.describe(lambda name: name + "=").split(" ")[1]
        assert first in doc, fact.name
    assert not re.search(r"--[a-z]", doc)  # no flag: Python's words


def _orient_actions():
    sub = build_parser()._subparsers._group_actions[0].choices["orient"]
    return {a.option_strings[0]: a for a in sub._actions if a.option_strings}


def test_the_parser_s_flags_come_from_the_declaration():
    actions = _orient_actions()
    for fact in GIVEN_FACTS:
        action = actions["--" + fact.name.replace("_", "-")]
        assert action.dest == fact.name
        assert (tuple(action.choices) if action.choices else None) == fact.choices
        assert action.metavar == fact.metavar
        assert action.help == fact.describe(lambda name: "--" + name.replace("_", "-"))


@pytest.mark.parametrize("location", [12, "12", (95, 0), (0, 0, -7000), (1, 2, 3, 4), (math.nan, 0), ("a", "b"),
                                      (0, 400), (True, 0)])
def test_an_impossible_location_is_refused_by_name(location):
    # issue 34.11: read_log took one number, "12" (as 1, 2), latitude 95, -7000 km and four numbers
    with pytest.raises(ValueError, match="location="):
        sf.read_log(SAMPLE, location=location)


def test_a_location_is_a_pair_a_triple_or_their_text():
    forms = [(48.1, 11.6), [48.1, 11.6], "48.1,11.6", (48.1, 11.6, 0.0), "48.1,11.6,0"]
    places = {sf.read_log(SAMPLE, location=f).conventions.position.value for f in forms}
    assert places == {(48.1, 11.6, 0.0)}


@pytest.mark.parametrize("location", ["95,0", "12", "0,0,-7000", "1,2,3,4"])
def test_the_command_line_refuses_the_same_places(capsys, location):
    code, _, err = run_cli(["orient", SAMPLE, f"--location={location}"], capsys)
    assert code == 2 and "--location" in err and "location=" not in err


def test_given_facts_refuse_an_unknown_name_and_a_choice_not_known():
    with pytest.raises(TypeError, match="accel_sgn"):
        given_facts({"accel_sgn": "gravity"})
    with pytest.raises(ValueError, match="accel_sign=: 'positive' not known; give accel_sign= gravity|acceleration"):
        sf.read_log(SAMPLE, accel_sign="positive")


def test_a_python_refusal_names_keywords_the_command_line_flags(capsys, tmp_path):
    path = tmp_path / "plain.csv"
    path.write_text("t,ax,ay,az,mx,my,mz\n" + "".join(f"{i},0,0,1,20,0,40\n" for i in range(10)))
    with pytest.raises(Unsettled) as exc:
        sf.read_log(path)
    assert "axes" in exc.value.parameters and "axes=" in str(exc.value) and "--axes" not in str(exc.value)
    code, _, err = run_cli(["orient", path, "--method", "ecompass"], capsys)
    assert code == 1 and "--axes" in err and "axes=" not in err
