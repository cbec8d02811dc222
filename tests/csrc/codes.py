"""The Python allocators' outcomes as the C API's one-byte codes, for the equality tests; and
the codes by their names in csrc/include/tinydsm.h (``CODE["DSM_E_DOMAIN"]``)."""

from __future__ import annotations

from tinydsm.toolchain.c_api import codes
from tinydsm.model.memory import InvariantError

#: The header's codes by name (enum dsm_code).
CODE = codes()


def code_of(result) -> int:
    """A Python AllocResult as the C return code: 0, or its AllocError."""
    return 0 if result.ok else int(result.error)


def py_check(allocator) -> int:
    """An allocator's check_invariants() as the C checker's code: 0, or its Invariant."""
    try:
        allocator.check_invariants()
    except InvariantError as exc:
        return int(exc.code)
    return 0
