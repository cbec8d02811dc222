"""The static stack bound of a target function: its frame plus its deepest call chain.

Read from the disassembly (tinydsm.toolchain.armv6m.disassemble), so library code (libgcc, newlib)
counts as much as the runtime's own. A function's frame is what its code pushes and
subtracts from SP (PUSH lists, ``sub sp, #imm``); its callees are the functions it reaches
with BL or branches to (a tail call counts like a call: a bound, never an underestimate).
gcc's ``-fstack-usage`` frames (tinydsm.toolchain.target_build.stack_usage) are the same numbers for
the functions gcc compiled; a test checks they agree. The emulator's painted-stack mark of a
call can never exceed the bound.
"""

from __future__ import annotations

import re
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from .armv6m import CONDITIONS, disassemble

__all__ = ["StackGraph", "stack_graph"]

_TARGET = re.compile(r"^[0-9a-f]+ <([^+>]+)>$")  # "10000dbc <f>": a function's start
_SUB_SP = re.compile(r"^sp,\s*(?:sp,\s*)?#(\d+)")


@dataclass(frozen=True, kw_only=True)
class StackGraph:
    frames: dict[str, int]  #: bytes each function pushes and subtracts
    calls: dict[str, frozenset[str]]  #: the functions each one reaches directly
    unknown: frozenset[str]  #: functions with an indirect call or a variable SP adjustment

    def bound(self, function: str) -> int | None:
        """The deepest stack ``function`` can use, in bytes; None when it is unbounded here
        (recursion, an indirect call or a variable-sized frame on some path). O(graph)."""
        memo: dict[str, int | None] = {}

        def depth(f: str, path: frozenset[str]) -> int | None:
            if f in path or f in self.unknown or f not in self.frames:
                return None
            if f not in memo:
                below = [depth(c, path | {f}) for c in self.calls.get(f, ())]
                memo[f] = None if None in below else self.frames[f] + max(below, default=0)
            return memo[f]

        return depth(function, frozenset())


def stack_graph(path: str | Path) -> StackGraph:
    """The frames and direct calls of every function of ``path``. O(instructions)."""
    frames: dict[str, int] = defaultdict(int)
    calls: dict[str, set[str]] = defaultdict(set)
    unknown: set[str] = set()
    for ins in disassemble(path):
        f, op = ins.function, ins.mnemonic.removesuffix(".n").removesuffix(".w")
        frames[f] += 0
        if op == "push":
            frames[f] += 4 * len(ins.operands.strip("{}").split(","))
        elif op == "sub" and ins.operands.startswith("sp"):
            m = _SUB_SP.match(ins.operands)
            if m:
                frames[f] += int(m.group(1))
            else:
                unknown.add(f)
        elif op == "blx" or (op == "bx" and ins.operands != "lr") or (op in ("mov", "add")
                                                                      and ins.operands.startswith("pc")):
            unknown.add(f)  # a call or jump through a register
        elif op in ("bl", "b") or (op.startswith("b") and op[1:] in CONDITIONS):
            m = _TARGET.match(ins.operands)
            if m and m.group(1) != f:
                calls[f].add(m.group(1))
    return StackGraph(frames=dict(frames), calls={f: frozenset(c) for f, c in calls.items()},
                      unknown=frozenset(unknown))
