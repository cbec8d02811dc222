"""The one naming rule shared by the config and the generator: a name is text a person
chooses; the generator derives its C identifier, unique among names of one kind."""

from __future__ import annotations

import pytest

from tinydsm.model.errors import ConfigError
from tinydsm.config.naming import MAX_NAME_LEN, c_identifier, c_identifiers, check_name


@pytest.mark.parametrize("name", ["AML", "move_square", "m1", "_x", "a" * MAX_NAME_LEN,
                                  "my-robot", "atomic-only", "no-motors", "a-b-c", "x-1", "-x"])
def test_names_a_person_chooses_are_accepted_verbatim(name: str) -> None:
    assert check_name("skills[0].name", name) == name


@pytest.mark.parametrize("name, ident", [("my-robot", "my_robot"), ("atomic-only", "atomic_only"),
                                         ("AML", "AML"), ("x-1", "x_1"), ("-x", "_x")])
def test_the_c_identifier_is_the_name_with_each_hyphen_an_underscore(name: str, ident: str) -> None:
    assert c_identifier("name", name) == ident


@pytest.mark.parametrize("name, why", [
    ("", "empty"), ("1ML", "not starting with a digit"), ("1-ML", "not starting with a digit"),
    ("é", "ASCII letters"), ("a\u202eb", "ASCII letters"), ("a\nb", "ASCII letters"),
    ("two words", "ASCII letters"), ("a.b", "ASCII letters"), ("int", "reserved word"),
    ("class", "reserved word"), ("uint32_t", "reserved word"), ("uint32-t", "reserved word"),
    ("_Foo", "reserved to"), ("-Foo", "reserved to"), ("a__b", "reserved to"), ("a--b", "reserved to"),
    ("a-_b", "reserved to"), ("dsm_step", "prefixes"), ("dsm-step", "prefixes"), ("TDSM-x", "prefixes"),
    ("a" * (MAX_NAME_LEN + 1), "at most"), ("-" * (MAX_NAME_LEN + 1), "at most"),
])
def test_names_no_c_identifier_can_come_from_are_refused(name: str, why: str) -> None:
    for check in (check_name, c_identifier):
        with pytest.raises(ConfigError, match=why) as exc:
            check("skills[0].name", name)
        assert exc.value.key == "skills[0].name"


def test_a_refusal_of_a_hyphenated_name_shows_its_c_identifier() -> None:
    with pytest.raises(ConfigError, match="its C identifier is uint32_t"):
        check_name("name", "uint32-t")


@pytest.mark.parametrize("value", [None, 3, ["AML"]])
def test_a_name_that_is_no_string_is_refused(value: object) -> None:
    with pytest.raises(ConfigError, match="must be a string"):
        check_name("name", value)


def test_a_long_name_is_not_echoed_whole() -> None:
    with pytest.raises(ConfigError) as exc:
        check_name("name", "x" * 10_000)
    assert len(str(exc.value)) < 200


def test_identifiers_of_one_kind_must_differ_after_derivation_and_the_refusal_names_both() -> None:
    assert c_identifiers([("skills[0].name", "ML-1"), ("skills[1].name", "ML-2")]) == ["ML_1", "ML_2"]
    with pytest.raises(ConfigError) as exc:
        c_identifiers([("skills[0].name", "ML"), ("skills[1].name", "ML_1"), ("skills[2].name", "ML-1")])
    assert exc.value.key == "skills[2].name"
    assert str(exc.value).startswith("skills[2].name = 'ML-1': gives the C identifier ML_1, "
                                     "as skills[1].name = 'ML_1' does")
