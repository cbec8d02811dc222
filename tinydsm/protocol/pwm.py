"""The motors' PWM: the period from the real clock and a force's duty level, defined once.

The firmware (tinydsm/codegen/firmware/pwm.hpp) computes the same integers at run time from
``clock_get_hz(clk_sys)`` and the config's ``[firmware] pwm_hz``, and prints ``pwm_div``
and ``pwm_top`` in its boot line; tests/codegen/test_generate_frame.py compiles pwm.hpp on
the host and compares it with these functions. An RP2040 PWM slice counts 0..wrap at
clk_sys / div and its output is high while the counter is below the level, so the period
is ``top = wrap + 1`` counts and a level of ``top`` is always high.
"""

from __future__ import annotations

__all__ = ["PWM_TOP_MAX", "PWM_DIV_MAX", "pwm_setup", "duty_level", "led_level"]

#: The level register is 16 bits, and a level of top (always high) must fit: top <= 65535.
PWM_TOP_MAX = 65535
#: The divider's integer part is 8 bits (the firmware uses no fractional part: no jitter).
PWM_DIV_MAX = 255


def pwm_setup(clk_hz: int, pwm_hz: int) -> tuple[int, int]:
    """(div, top) for a PWM of ``pwm_hz`` at ``clk_hz``: the smallest integer divider whose
    period fits the 16-bit counter, so the duty has the most steps; top is the period in
    divided counts, rounded. The frequency is then clk_hz / (div * top). Raises ValueError
    outside what the hardware can do (the config's range keeps to it)."""
    if clk_hz <= 0 or pwm_hz <= 0:
        raise ValueError(f"clock {clk_hz} Hz and PWM {pwm_hz} Hz must be positive")
    period = (clk_hz + pwm_hz // 2) // pwm_hz  # clk_sys cycles per PWM period, rounded
    div = max(1, (period + PWM_TOP_MAX - 1) // PWM_TOP_MAX)
    top = min(PWM_TOP_MAX, (period + div // 2) // div)
    if div > PWM_DIV_MAX or top < 2:
        raise ValueError(f"a {pwm_hz} Hz PWM is out of reach at {clk_hz} Hz")
    return div, top


def duty_level(force: int, top: int) -> int:
    """The PWM level of a Q16.16 force: |force| of the period ``top``, truncated; |force| >= 1
    (0x10000) is ``top``, always high. The sign goes to the direction pin. O(1)."""
    magnitude = min(abs(force), 0x10000)
    return top if magnitude == 0x10000 else (magnitude * top) >> 16


def led_level(duty: int, top: int) -> int:
    """The PWM level of an LED's Q16.16 duty: duty_level of a positive duty, dark at <= 0 (an
    LED has no direction pin). O(1)."""
    return duty_level(duty, top) if duty > 0 else 0
