"""The firmware's wire protocol, defined once for the firmware and every host that talks to it.

- ``frame``: the pose frame the host sends (COBS, CRC-16);
- ``pwm``: a motor force's PWM level, from the real clock;
- ``log``: the firmware's log lines, their format and the host's parser.

The generator (``tinydsm.codegen``), the simulated camera (``tinydsm.sim``), the host link
(``tinydsm.link``) and the emulated board (``tinydsm.hil``) all use these; they import only the
standard library and ``tinydsm.model``.
"""
