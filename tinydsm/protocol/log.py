"""The firmware's log lines: their format, defined once, and the host's parser.

The generated firmware prints one line per event on its log (``[firmware] log``: USB, the
link's TX, or nothing). Each line is a tag and ``name=value`` fields, integers only, in a
fixed order::

    boot watchdog=0 clk_sys_hz=125000000 pwm_div=1 pwm_top=6250 link_timeout_ms=1000 watchdog_ms=2000
    pose step=12 seq=4711
    scalar step=12 sensor=1 seq=7 value=134217728
    act step=12 k=0 force0=32768 tau0=500 duty0=3125 force1=-32768 tau1=500 duty1=3125
    step step=12 skill=3 f=61234 learning=1 accepted=0 actions=1 force0=... duty1=3125 frames_ok=40 ...
    timeout step=13 ms=1000 frames_ok=40 bad_crc=0 bad_length=0 skipped=0 overruns=0
    error step=13 call=2 code=72

After the boot line, the flash store's line (docs/persistence.md), text like the budget line::

    restored generation 12 from slot A1
    clean start: no snapshot in flash

and, first of all, the budget line (``tinydsm.codegen.pico.budget_line``, what ``tinydsm budget``
reports), whose tag is ``tinydsm``. The firmware's formats (tinydsm/codegen/firmware/log_lines.cpp)
are ``c_format`` and ``c_formats`` of these, and ``STORE_LINES``' formats; it formats every line itself
and writes it with its newline at once (puts). A test compiles it on the host and parses what it prints.
Forces are Q16.16, taus ms, f Q16.16; a duty is the PWM level (``tinydsm.protocol.pwm``).

The act and step lines carry one command per actuator of the SAS, in ``[sas] actuators``
order: ``force<k> tau<k> duty<k>`` for k = 0 .. n - 1 (a LineFormat's ``group``). ``force<k>``
is command k's value, the C API's ``dsm_command.value`` (Q16.16: a motor's force, an LED's
duty); ``duty<k>`` the PWM level its driver drives (0 for an actuator the firmware has no
driver for). The millirobot's lines (two motors) are the same text as before the group.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from tinydsm.model.persist import BOOT_REASONS, BOOT_RESTORED, Boot

__all__ = ["LineFormat", "LogLine", "LogLineError", "LINES", "BUDGET_TAG", "CALLS", "STORE_LINES", "COMMAND",
           "render_line", "render_restored", "render_clean", "boot_line", "parse_line", "c_format"]


class LogLineError(ValueError):
    """A line with a firmware tag whose fields are not that tag's."""


@dataclass(frozen=True)
class LineFormat:
    """One kind of log line: its tag and fields in order; ``signed`` fields print as int32."""

    tag: str
    fields: tuple[str, ...]
    signed: frozenset[str] = frozenset()
    #: a group of fields repeated n >= 1 times after ``fields``, numbered 0 .. n - 1
    #: (``force0 tau0 duty0 force1 ...``): one per actuator; ``signed`` names them unnumbered
    group: tuple[str, ...] = ()
    #: the fields after the group
    tail: tuple[str, ...] = ()

    def c_format(self) -> str:
        """The printf-style format the firmware formats a line without a group with: ``%ld``
        for a signed field, ``%lu`` for an unsigned one (the C side casts to long / unsigned
        long); the firmware writes it with its newline (puts). A line with a group is
        formatted in three parts (c_formats)."""
        if self.group:
            raise ValueError(f"the {self.tag!r} line is formatted in parts: c_formats")
        return self.tag + self._c(self.fields)

    def c_formats(self) -> tuple[str, str, str]:
        """A line with a group as the firmware formats it into one buffer: the head (tag and
        fields), each group member's fields with its number first (``%lu``, the member k), and
        the tail. The firmware then writes the buffer with its newline at once (puts)."""
        group = "".join(f" {f}%lu=%{'ld' if f in self.signed else 'lu'}" for f in self.group)
        return self.tag + self._c(self.fields), group, self._c(self.tail)

    def _c(self, fields: tuple[str, ...]) -> str:
        return "".join(f" {f}=%{'ld' if f in self.signed else 'lu'}" for f in fields)

    def names(self, n: int = 0) -> tuple[str, ...]:
        """The line's field names in order, with ``n`` members of its group."""
        return (*self.fields, *(f"{f}{k}" for k in range(n) for f in self.group), *self.tail)

    def render(self, values: dict[str, int]) -> str:
        """The line (no newline) for ``values``, as the firmware prints it; a group's members
        are the numbered fields present (0 .. n - 1)."""
        n = 0
        while self.group and f"{self.group[0]}{n}" in values:
            n += 1
        if self.group and n == 0:
            raise KeyError(f"{self.tag}: no {self.group[0]}0: a line of at least one actuator")
        names = self.names(n)
        if set(values) != set(names):
            raise KeyError(f"{self.tag}: fields {sorted(set(values) ^ set(names))}")
        for f in names:
            signed = f in self.signed or (f not in self.fields + self.tail and f.rstrip("0123456789") in self.signed)
            lo, hi = (-(1 << 31), (1 << 31) - 1) if signed else (0, (1 << 32) - 1)
            if not lo <= values[f] <= hi:
                raise ValueError(f"{self.tag}.{f} = {values[f]} is outside its 32-bit type")
        return self.tag + "".join(f" {f}={values[f]}" for f in names)


_COUNTERS = ("frames_ok", "bad_crc", "bad_length", "skipped", "overruns")
#: One actuator's command in the act and step lines: dsm_command's value and tau, and the PWM
#: level its driver drives.
COMMAND = ("force", "tau", "duty")

#: Every line the firmware prints but the budget line, by tag.
LINES = {fmt.tag: fmt for fmt in (
    # after the budget line: why the board booted (1: the watchdog reset a hung loop), the
    # clock the PWM is derived from and the PWM's divider and period (duty levels are of
    # pwm_top), the link timeout and the watchdog's
    LineFormat("boot", ("watchdog", "clk_sys_hz", "pwm_div", "pwm_top", "link_timeout_ms", "watchdog_ms")),
    # one good frame a read of step `step` took, by its packet's seq, printed as the read
    # returns: which frame the firmware read, whatever else the host sent about then
    LineFormat("pose", ("step", "seq")),
    # one scalar reading (an ADC sensor's) of step `step`: the sensor's [sas] index and the
    # packet read_scalar returned (its seq, its value in Q16.16), printed as the read returns
    LineFormat("scalar", ("step", "sensor", "seq", "value"), frozenset({"value"})),
    # one executed action of step `step`, its k-th (0-based), printed before the actuators
    # start: one command per [sas] actuator
    LineFormat("act", ("step", "k"), frozenset({"force"}), group=COMMAND),
    # one finished step: dsm_step_info's step, selected skill and f (Q16.16), whether it
    # learned and accepted, its action count and last action, and the link's counters so far
    LineFormat("step", ("step", "skill", "f", "learning", "accepted", "actions"), frozenset({"skill", "f", "force"}),
               group=COMMAND, tail=_COUNTERS),
    # no good frame for `ms`: the step ended with the runtime's IO code, the motors are
    # stopped and step `step` is tried again
    LineFormat("timeout", ("step", "ms", *_COUNTERS)),
    # a runtime call failed (`call`: CALLS) with `code`; the firmware stops the motors and halts
    LineFormat("error", ("step", "call", "code")),
)}
#: The budget line's first word; the rest is ``tinydsm.codegen.pico.budget_line``'s text.
BUDGET_TAG = "tinydsm"
#: The error line's ``call``: which runtime call failed.
CALLS = {1: "dsm_init", 2: "dsm_step", 3: "pwm_setup",  # 3: [firmware] pwm_hz out of reach at clk_sys
         4: "store_check",  # the snapshot store overlaps the firmware in flash (code: where it ends, KiB)
         5: "dsm_persist_boot", 6: "dsm_persist_save"}
#: The store's boot line by tag: its format (the firmware's, written with its newline) and its
#: pattern. The restored line names the generation and the slot (persist.StoreGeometry.slot_name),
#: the clean one the reason (persist.BOOT_REASONS).
STORE_LINES = {
    "restored": ("restored generation %lu from slot %s", re.compile(r"restored generation (\d{1,10}) from slot (\w+)")),
    "clean": ("clean start: %s", re.compile(r"clean start: (.+)")),
}


def render_restored(generation: int, slot: str) -> str:
    """The store's line after a restore, as the firmware prints it (without the newline)."""
    return STORE_LINES["restored"][0].replace("%lu", str(generation)).replace("%s", slot)


def render_clean(reason: str) -> str:
    """The store's line for a clean start (persist.BOOT_REASONS' reason)."""
    return STORE_LINES["clean"][0].replace("%s", reason)


def boot_line(boot: Boot) -> str:
    """The store's line the firmware prints after a boot that found ``boot``."""
    if boot.outcome == BOOT_RESTORED:
        return render_restored(boot.generation, boot.slot_name)
    return render_clean(BOOT_REASONS[boot.outcome])


@dataclass(frozen=True)
class LogLine:
    """A parsed line: its tag and fields; a budget line has ``text`` and no fields."""

    tag: str
    values: dict[str, int]
    text: str = ""

    def __getitem__(self, field: str) -> int:
        return self.values[field]

    @property
    def commands(self) -> list[tuple[int, int, int]]:
        """An act or step line's (force, tau, duty) per actuator, in [sas] order."""
        out, k = [], 0
        while f"force{k}" in self.values:
            out.append((self.values[f"force{k}"], self.values[f"tau{k}"], self.values[f"duty{k}"]))
            k += 1
        return out


def c_format(tag: str) -> str:
    """The firmware's format of ``tag``'s line (LineFormat.c_format)."""
    return LINES[tag].c_format()


def render_line(tag: str, **values: int) -> str:
    """``tag``'s line for ``values``, exactly as the firmware prints it (without the newline)."""
    return LINES[tag].render(values)


_INT = r"(-?\d{1,10})"


def _pattern(fmt: LineFormat) -> re.Pattern:
    """The line's regex: one group per field; a group's members all in one (_members)."""
    fields = "".join(rf" {re.escape(f)}={_INT}" for f in fmt.fields)
    tail = "".join(rf" {re.escape(f)}={_INT}" for f in fmt.tail)
    member = "".join(rf" {re.escape(f)}\d{{1,3}}=-?\d{{1,10}}" for f in fmt.group)
    return re.compile(re.escape(fmt.tag) + fields + (f"((?:{member})+)" if fmt.group else "") + tail)


_PATTERNS = {tag: _pattern(fmt) for tag, fmt in LINES.items()}
_MEMBER = re.compile(r" ([a-z_]+?)(\d{1,3})=(-?\d{1,10})")


def _members(fmt: LineFormat, text: str) -> dict[str, int] | None:
    """A group's fields, or None when they are not numbered 0, 1, ... in the group's order."""
    found = _MEMBER.findall(text)
    values = {}
    for i, (name, k, v) in enumerate(found):
        if name != fmt.group[i % len(fmt.group)] or int(k) != i // len(fmt.group) or k != str(int(k)):
            return None
        values[f"{name}{k}"] = int(v)
    return values


def parse_line(line: str) -> LogLine | None:
    """The firmware line ``line`` (a trailing CR/LF is ignored), or None for a line that
    carries no firmware tag (other output on the same log). Raises LogLineError for a line
    with a tag whose fields are missing, out of order, not integers or out of range."""
    text = line.rstrip("\r\n")
    tag = text.split(" ", 1)[0]
    if tag == BUDGET_TAG:
        return LogLine(tag, {}, text)
    if tag in STORE_LINES:
        m = STORE_LINES[tag][1].fullmatch(text)
        if m is None:
            raise LogLineError(f"not a {tag!r} line: {text!r}")
        if tag == "restored":
            return LogLine(tag, {"generation": int(m.group(1))}, m.group(2))
        return LogLine(tag, {}, m.group(1))
    fmt = LINES.get(tag)
    if fmt is None:
        return None
    match = _PATTERNS[tag].fullmatch(text)
    if match is None:
        raise LogLineError(f"not a {tag!r} line ({' '.join(fmt.names(1))}): {text!r}")
    groups = match.groups()
    values = dict(zip(fmt.fields, map(int, groups)))
    if fmt.group:
        members = _members(fmt, groups[len(fmt.fields)])
        if members is None:
            raise LogLineError(f"not a {tag!r} line: its {' '.join(fmt.group)} fields are not numbered 0, 1, ...: "
                               f"{text!r}")
        values |= members
        values |= dict(zip(fmt.tail, map(int, groups[len(fmt.fields) + 1:])))
    try:
        fmt.render(values)  # the range checks
    except ValueError as exc:
        raise LogLineError(f"{exc}: {text!r}") from None
    return LogLine(tag, values)
