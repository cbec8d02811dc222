"""A config's TOML: the document read safely (``read_toml``) and its tables read key by key
(``Table``), every error naming its key path (``skills[2].requires``) and the offending value.

The robot (``tinydsm.config.robot``) and experiment (``tinydsm.config.experiment``) configs
are both read through here.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any, Iterable, Mapping

from tinydsm.model.errors import ConfigError, closest, did_you_mean
from tinydsm.model.fixed import Q16_MAX, Q16_MIN, q16_from_float, q16_to_float

from .files import MAX_DEPTH, check_depth, read_input, unparsable

__all__ = ["Table", "read_toml", "toml_value", "toml_key", "MAX_CONFIG_BYTES"]

#: A robot config is a few KiB; the largest ``tinydsm scale`` writes (and refuses beyond) is this:
#: some 4,900 instances of ML, nearly twice the built-in robot's capacity (tinydsm/plan/scale.py).
MAX_CONFIG_BYTES = 1 << 20
_MAX_EXACT = 1 << 53  # integers beyond this have no exact double
_Q16_LO, _Q16_HI = q16_to_float(Q16_MIN), q16_to_float(Q16_MAX)


# --- reading helpers: each names the key it reads -------------------------------------------


def _range(lo: float | None, hi: float | None) -> str:
    if lo is None:
        return f"must be at most {hi:g}"
    if hi is None:
        return f"must be at least {lo:g}"
    return f"must be in [{lo:g}, {hi:g}]"


#: What each Python type a key is read as is called in TOML, for the errors.
_TOML_TYPES = {str: "a string", int: "an integer", float: "a float", bool: "true or false", list: "an array",
               dict: "a table", object: "a value"}


class Table:
    """A TOML table read with key paths for errors, refusing unknown keys at the end."""

    def __init__(self, data: Any, path: str) -> None:
        if not isinstance(data, Mapping):
            raise ConfigError(path, data, "must be a table")
        self.data, self.path, self.used = data, path, set()

    def key(self, k: str) -> str:
        return f"{self.path}.{k}" if self.path else k

    def get(self, k: str, default: Any = ..., types: tuple[type, ...] = (object,)) -> Any:
        self.used.add(k)
        if k not in self.data:
            if default is ...:
                raise self.missing(k)
            return default
        v = self.data[k]
        if isinstance(v, bool) and bool not in types or not isinstance(v, types):
            names = "a number" if set(types) == {int, float} else " or ".join(_TOML_TYPES[t] for t in types)
            raise ConfigError(self.key(k), v, f"must be {names}")
        return v

    def number(self, k: str, default: Any = ..., *, positive: bool = False,
               lo: float | None = None, hi: float | None = None) -> float:
        """A finite int or float in the key's range. An integer too large for a double is
        compared exactly, so it is refused by its range, never by an OverflowError."""
        v = self.get(k, default, (int, float))
        if isinstance(v, float) and not math.isfinite(v):
            raise ConfigError(self.key(k), v, "must be finite")
        if positive and not v > 0:
            raise ConfigError(self.key(k), v, "must be positive" if hi is None else f"must be in (0, {hi:g}]")
        if lo is not None and v < lo or hi is not None and v > hi:
            raise ConfigError(self.key(k), v, _range(lo, hi))
        if isinstance(v, int) and abs(v) > _MAX_EXACT:  # no range given: still refuse what no double holds
            raise ConfigError(self.key(k), v, "is too large")
        return v

    def q16(self, k: str, default: Any = ..., **kw: Any) -> int:
        """A number stored as Q16.16; without its own bounds, the Q16.16 range bounds it."""
        kw.setdefault("lo", _Q16_LO)
        kw.setdefault("hi", _Q16_HI)
        v = self.number(k, default, **kw)
        q = q16_from_float(float(v))
        if kw.get("positive") and q <= 0:  # a positive value that rounds to 0 in Q16.16
            raise ConfigError(self.key(k), v, "must be at least 2^-17 (it rounds to 0 in Q16.16)")
        return q

    def integer(self, k: str, default: Any = ..., **kw: Any) -> int:
        v = self.number(k, default, **kw)
        if v != int(v):
            raise ConfigError(self.key(k), v, "must be a whole number")
        return int(v)

    def names(self, k: str, default: Any = (), *, unique: bool = True) -> tuple[str, ...]:
        v = self.get(k, default if default is ... else list(default), (list,))
        for i, item in enumerate(v):
            if not isinstance(item, str) or not item:
                raise ConfigError(f"{self.key(k)}[{i}]", item, "must be a non-empty name")
        if unique and len(set(v)) != len(v):
            raise ConfigError(self.key(k), v, "has duplicate names")
        return tuple(v)

    def table(self, k: str) -> "Table":
        return Table(self.get(k, {}, (dict,)), self.key(k))

    def done(self) -> None:
        extra = sorted(set(self.data) - self.used)
        if extra:
            raise self.unknown(extra[0], self.used)  # the keys read here are the table's known ones

    def unknown(self, k: str, known: Iterable[str]) -> ConfigError:
        """The error for the key ``k``, none of ``known``: it names the one ``k`` likely misspells."""
        return ConfigError(self.key(k), self.data[k], "is not a known key" + did_you_mean(k, set(known) - set(self.data)))

    def missing(self, k: str, problem: str = "is required") -> ConfigError:
        """The error for the required key ``k``, absent: it names a key of the table that may misspell it."""
        typo = closest(k, [x for x in self.data if x not in self.used])
        return ConfigError(self.key(k), None, problem + (f" (is {typo!r} a typo of it?)" if typo else ""))


#: One component of a dotted key (``a.b.c``), bare or quoted, with the spaces around it.
_KEY_PART = re.compile(r"\s*(?:[A-Za-z0-9_-]+|\"[^\"\n]*\"|'[^'\n]*')\s*")


def _check_dotted_keys(key: str, path: str, text: str, words: str) -> None:
    """Refuse a dotted key of more than MAX_DEPTH components before tomllib sees it: it
    nests that deep, and tomllib takes time quadratic in its length (a minute for 50,000).
    O(text): the runs of key-like pieces between dots are counted."""
    run = 0
    for piece in text.split("."):
        run = run + 1 if _KEY_PART.fullmatch(piece) else 0
        if run >= MAX_DEPTH:
            raise ConfigError(key, path, f"nests more than {MAX_DEPTH} levels deep (a dotted key); not {words}")


def read_toml(path: str | Path | None, what: str) -> dict[str, Any]:
    """The TOML document at ``path`` (None: the built-in robot); a regular file of UTF-8
    text, at most MAX_CONFIG_BYTES and MAX_DEPTH levels deep (tinydsm.config.files), else a
    ConfigError naming ``--<what>``."""
    key, words = f"--{what}", {"config": "a robot config", "experiment": "an experiment config"}[what]
    if path is None:
        raw = resources.files("tinydsm").joinpath("configs/millirobot.toml").read_bytes()
    else:
        raw = read_input(key, path, MAX_CONFIG_BYTES, words, ConfigError)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(key, str(path), f"is not UTF-8 text (byte {raw[exc.start]:#04x} at offset "
                                          f"{exc.start}); TOML files are UTF-8") from None
    if text.startswith("\ufeff"):  # tomllib's own error would be "Invalid statement (at line 1, column 1)"
        raise ConfigError(key, str(path), "starts with a byte-order mark (U+FEFF), which TOML does not allow; "
                                          "save it as UTF-8 without one")
    _check_dotted_keys(key, str(path), text, words)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(key, str(path), f"malformed TOML: {exc}") from None
    except (RecursionError, ValueError) as exc:
        raise unparsable(key, str(path), exc, words, ConfigError) from None
    check_depth(key, str(path), data, words, ConfigError)
    return data


def toml_value(v: object) -> str:
    """A value as TOML, inline: a table, an array, a string, a boolean or a number. A float
    prints exactly (repr), a string as a basic string: JSON's escapes are TOML's, and with
    every non-ASCII character escaped too, DEL and the control characters are, as TOML asks."""
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v)


def toml_key(k: str) -> str:
    """A key as TOML: bare where it may be, else a basic string."""
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)
