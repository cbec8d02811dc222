"""The one naming rule: a name is text a person chooses; the generator derives its C identifier.

A skill, sensor, actuator or robot name (and a KG entity's type) is chosen by the
person who writes the config: ``my-robot``, ``atomic-only``. Every command takes it
as written; only ``tinydsm/codegen/`` emits C, and it uses the name's C identifier instead
(``c_identifier``: each ``-`` becomes ``_``). The config refuses a name no C
identifier can come from, so a config that loads can always be generated. The rule,
after nanopb's ``NamingStyleC``:

- ASCII letters, digits, ``-`` and ``_``, not starting with a digit;
- 1 to ``MAX_NAME_LEN`` characters (C guarantees 31 significant initial
  characters of an external identifier);
- its C identifier is not a C or C++ keyword, not reserved to the implementation
  (``_`` followed by an upper-case letter or a second ``_``, or any ``__`` inside),
  and not a name the generated code itself uses (``dsm_`` / ``tdsm_`` prefixes).

Two names of one kind whose C identifiers are equal (``ML-1`` and ``ML_1``) are
distinct to the model, but the generator refuses them, naming both
(``c_identifiers``).
"""

from __future__ import annotations

import re
from typing import Iterable

from tinydsm.model.errors import ConfigError

__all__ = ["check_name", "c_identifier", "c_identifiers", "MAX_NAME_LEN", "RESERVED_WORDS"]

MAX_NAME_LEN = 31

#: C17 and C++17 keywords, and the macro-like names a freestanding build predefines.
RESERVED_WORDS = frozenset("""
    alignas alignof and and_eq asm auto bitand bitor bool break case catch char char8_t char16_t
    char32_t class compl concept const consteval constexpr constinit const_cast continue co_await
    co_return co_yield decltype default delete do double dynamic_cast else enum explicit export
    extern false float for friend goto if inline int long mutable namespace new noexcept not
    not_eq nullptr operator or or_eq private protected public register reinterpret_cast requires
    restrict return short signed sizeof static static_assert static_cast struct switch template
    this thread_local throw true try typedef typeid typename union unsigned using virtual void
    volatile wchar_t while xor xor_eq _Alignas _Alignof _Atomic _Bool _Complex _Generic
    _Imaginary _Noreturn _Static_assert _Thread_local
    NULL EOF main errno assert offsetof
    int8_t uint8_t int16_t uint16_t int32_t uint32_t int64_t uint64_t size_t
""".split())

_NAME = re.compile(r"[A-Za-z_-][A-Za-z0-9_-]*")
_SHOWN = 40  # characters of a refused name echoed in the error


def _shown(name: str) -> str:
    return name if len(name) <= _SHOWN else name[:_SHOWN] + "..."


def c_identifier(key: str, name: object) -> str:
    """The C identifier of ``name``: each ``-`` becomes ``_``. Raises ConfigError naming
    ``key`` when ``name`` breaks the naming rule (so no C identifier can come from it)."""
    if not isinstance(name, str):
        raise ConfigError(key, name, "must be a string")
    if not name:
        raise ConfigError(key, name, "must not be empty")
    if len(name) > MAX_NAME_LEN:
        raise ConfigError(key, _shown(name), f"is {len(name)} characters; at most {MAX_NAME_LEN}")
    if not _NAME.fullmatch(name):
        raise ConfigError(key, _shown(name), "must be ASCII letters, digits, - and _, "
                                             "not starting with a digit")
    ident = name.replace("-", "_")
    its = "" if ident == name else f" (its C identifier is {ident})"
    if ident in RESERVED_WORDS:
        raise ConfigError(key, name, f"is a reserved word of C/C++{its}")
    if "__" in ident or re.match(r"_[A-Z]", ident):
        raise ConfigError(key, name, f"is reserved to the C implementation{its}: a double underscore "
                                     "(or --), or _ (or -) and a capital")
    if ident.lower().startswith(("dsm_", "tdsm_")):
        raise ConfigError(key, name, f"the prefixes dsm_ and tdsm_ (or dsm-, tdsm-) belong to the "
                                     f"generated code{its}")
    return ident


def check_name(key: str, name: object) -> str:
    """Return ``name`` as written if it keeps the naming rule; else raise ConfigError naming ``key``."""
    c_identifier(key, name)
    return name  # type: ignore[return-value]  # c_identifier refused anything but a str


def c_identifiers(named: Iterable[tuple[str, str]]) -> list[str]:
    """The C identifiers of (key, name) pairs of one kind, in order. O(n).

    Raises ConfigError naming both keys and names when two names give the same
    identifier (``ML-1`` and ``ML_1``), or naming the key of a name that breaks the rule.
    """
    seen: dict[str, tuple[str, str]] = {}
    out = []
    for key, name in named:
        ident = c_identifier(key, name)
        if ident in seen:
            first_key, first = seen[ident]
            raise ConfigError(key, name, f"gives the C identifier {ident}, as {first_key} = {first!r} "
                                         "does; names must differ after - becomes _")
        seen[ident] = (key, name)
        out.append(ident)
    return out
