"""The Python allocators' outcomes as the C API's one-byte codes, for the equality tests."""

from __future__ import annotations

from tinydsm.model.memory import InvariantError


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
