"""tinydsm: the tinyDSM reference model, in fixed point, as the firmware computes it."""

__version__ = "0.1.0"
