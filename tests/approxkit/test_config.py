"""Configs: JSON in and out, validation against sites, clear errors."""

import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

import approxkit as ak

from .test_knobs import knobs


@ak.approximable
def body(xs):
    total = 0
    for x in xs:
        total += x
    return total


SITE = f"{__name__}.body:for_x"


@given(st.dictionaries(st.from_regex(r"[a-z]{1,8}\.[a-z]{1,8}:[a-z_]{1,8}", fullmatch=True), knobs, max_size=5))
def test_json_round_trip(mapping):
    config = ak.Config(mapping)
    again = ak.Config.from_json(config.to_json())
    assert again == config and hash(again) == hash(config)
    assert json.loads(config.to_json()) == {k: str(v) for k, v in mapping.items()}


def test_from_json_file(tmp_path):
    path = tmp_path / "cfg.json"
    path.write_text(json.dumps({SITE: "modulo:0.5"}))
    config = ak.Config.from_json(path)
    assert config[SITE] == ak.Modulo(0.5)
    with ak.use(config):
        assert body([1, 2, 3, 4]) == 4


@pytest.mark.parametrize(
    ("source", "fragment"),
    [
        ('{"a.b:c": "modulo:0.5"', "not valid JSON"),
        ('["modulo:0.5"]', "must be a JSON object"),
        ('{"no-colon": "exact"}', "malformed"),
        ('{"a.b:c": "modulo:1.5"}', "out of range"),
        ('{"a.b:c": 3}', "is not text"),
    ],
)
def test_malformed_configs(source, fragment):
    with pytest.raises(ak.ConfigError, match=fragment):
        ak.Config.from_json(source)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ak.ConfigError, match="does not exist"):
        ak.Config.from_json(tmp_path / "nope.json")


def test_unknown_site_suggests_the_close_ones():
    with pytest.raises(ak.ConfigError, match=r"unknown site id .*body:for_y.*did you mean .*body:for_x"):
        with ak.use({f"{__name__}.body:for_y": "modulo:0.5"}):
            pass


def test_config_is_immutable_and_ordered():
    a = ak.Config({"z.f:a": "exact", "a.f:b": "modulo:0.5"})
    assert list(a) == ["a.f:b", "z.f:a"]
    assert a.with_knob("a.f:b", "exact") != a and a["a.f:b"] == ak.Modulo(0.5)
    assert not a.is_exact and ak.Config({"a.f:b": "modulo:0"}).is_exact
