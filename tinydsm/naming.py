"""The one naming rule: names from configs become C identifiers in generated firmware.

A skill, sensor, actuator or robot name is used verbatim as (part of) a C++
identifier by ``codegen/``, so the config refuses any name the generator could
not emit. The rule, after nanopb's ``NamingStyleC``:

- ASCII letters, digits and ``_``, not starting with a digit;
- 1 to ``MAX_NAME_LEN`` characters (C guarantees 31 significant initial
  characters of an external identifier);
- not a C or C++ keyword, not reserved to the implementation (``_`` followed by
  an upper-case letter or a second ``_``, or any ``__`` inside), and not a
  name the generated code itself uses (``dsm_`` / ``DSM_`` prefixes).
"""

from __future__ import annotations

import re

from .errors import ConfigError

__all__ = ["c_identifier", "MAX_NAME_LEN", "RESERVED_WORDS"]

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

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_SHOWN = 40  # characters of a refused name echoed in the error


def _shown(name: str) -> str:
    return name if len(name) <= _SHOWN else name[:_SHOWN] + "..."


def c_identifier(key: str, name: object) -> str:
    """Return ``name`` if it is usable as a C identifier; else raise ConfigError naming ``key``."""
    if not isinstance(name, str):
        raise ConfigError(key, name, "must be a string")
    if not name:
        raise ConfigError(key, name, "must not be empty")
    if len(name) > MAX_NAME_LEN:
        raise ConfigError(key, _shown(name), f"is {len(name)} characters; at most {MAX_NAME_LEN}")
    if not _IDENT.fullmatch(name):
        raise ConfigError(key, _shown(name), "must be a C identifier: ASCII letters, digits and _, "
                                             "not starting with a digit")
    if name in RESERVED_WORDS:
        raise ConfigError(key, name, "is a reserved word of C/C++")
    if "__" in name or re.match(r"_[A-Z]", name):
        raise ConfigError(key, name, "is reserved to the C implementation (a double underscore, "
                                     "or _ and a capital)")
    if name.lower().startswith(("dsm_", "tdsm_")):
        raise ConfigError(key, name, "the prefixes dsm_ and tdsm_ belong to the generated code")
    return name
