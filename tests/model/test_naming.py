"""The one naming rule shared by the config and the generator."""

from __future__ import annotations

import pytest

from tinydsm.errors import ConfigError
from tinydsm.naming import MAX_NAME_LEN, c_identifier


@pytest.mark.parametrize("name", ["AML", "move_square", "m1", "_x", "a" * MAX_NAME_LEN])
def test_identifiers_are_accepted_verbatim(name: str) -> None:
    assert c_identifier("skills[0].name", name) == name


@pytest.mark.parametrize("name, why", [
    ("", "empty"), ("1ML", "C identifier"), ("no-motors", "C identifier"), ("é", "C identifier"),
    ("a\u202eb", "C identifier"), ("a\nb", "C identifier"), ("int", "reserved word"),
    ("class", "reserved word"), ("uint32_t", "reserved word"), ("_Foo", "reserved to"),
    ("a__b", "reserved to"), ("dsm_step", "prefixes"), ("a" * (MAX_NAME_LEN + 1), "at most"),
])
def test_names_that_cannot_be_c_identifiers_are_refused(name: str, why: str) -> None:
    with pytest.raises(ConfigError, match=why) as exc:
        c_identifier("skills[0].name", name)
    assert exc.value.key == "skills[0].name"


def test_a_long_name_is_not_echoed_whole() -> None:
    with pytest.raises(ConfigError) as exc:
        c_identifier("name", "x" * 10_000)
    assert len(str(exc.value)) < 200
