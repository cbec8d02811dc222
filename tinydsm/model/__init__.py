"""The model: the specification the firmware implements, in fixed-point integers.

``csrc/src/`` mirrors it file for file (``tinydsm/model/<p>.py`` <-> ``csrc/src/<p>.cpp``/``.hpp``,
docs/architecture.md). It imports only the standard library and ``tinydsm.model``.
"""
