"""Light: the LEDs, the room's ambient light and the brightness sensor beside the pymunk body.

The paper's lighting example (Sec. III-A-2): "a robot that has an LED actuator paired with a
nearby brightness sensor". Everything here is in ADC counts at the sensor, the RP2040's 12-bit
ADC (0..4095); a sensor reading is what that ADC returns. Floats: this is the physics world,
and only the integer reading crosses into the DSM. Every magnitude is a ``light_*`` field of
WorldParams (tinydsm/config/world.py); docs/world.md ("Light") gives each with its bound.

* An LED (one per ``led`` actuator): its light at the sensor is
  ``led_counts * gain * u ** gamma`` with ``u = (duty - knee) / (1 - knee)`` past the knee and
  dark at or below it. Each unit's gain and knee are drawn once from the seed, within
  ``1 +- gain_spread`` and ``knee +- knee_spread``: two robots with the same config differ.
  The duty latches: the LED keeps it until its next command (docs/skills.md, "latch").
* Ambient light: ``ambient + drift * (0.6 sin(2 pi t / P + a) + 0.4 sin(2 pi t / (phi P) + b))``,
  phases a, b drawn from the seed, phi the golden ratio (so it never repeats within a run). A
  function of simulated time alone, bounded by ``ambient +- drift``.
* Shading: a sensor facing ``sensor_deg`` off the heading, under light coming from
  ``source_deg`` (arena frame), keeps ``1 - shade (1 - cos d) / 2`` of the ambient, d the angle
  between where it faces and where the light comes from. shade = 0 (the default) is no shading.
* The sensor: the sum of the LEDs and the (shaded) ambient, plus Gaussian noise of sigma counts,
  rounded to a count and clipped to 0..4095.

Draws come from the light's own stream of the world's seed, so a robot without light draws
nothing here and its world stream (push, camera) is exactly as without this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tinydsm.config.world import WorldParams
from tinydsm.model.rng import Rng

__all__ = ["Light", "LedUnit", "STREAM_LIGHT", "ADC_MAX", "DRIFT_WEIGHTS", "DRIFT_RATIO", "led_output",
           "adc_counts", "drift_slope_max"]

#: The light's draws: a stream of its own (the world's is 2, the link faults' 3).
STREAM_LIGHT = 4
#: The RP2040 ADC's largest count: 12 bits.
ADC_MAX = 4095
#: The drift's two components: weights summing to 1, so |ambient - mean| <= light_drift_counts.
DRIFT_WEIGHTS = (0.6, 0.4)
#: The second component's period over the first's: the golden ratio, never a whole ratio.
DRIFT_RATIO = (1.0 + math.sqrt(5.0)) / 2.0


@dataclass(frozen=True)
class LedUnit:
    """One LED as built: its gain (1 = nominal) and its knee (a duty in [0, 1))."""

    gain: float
    knee: float


def led_output(duty: float, unit: LedUnit, gamma: float) -> float:
    """The LED's light as a share of a nominal LED's at full duty: 0 up to the knee, then
    gain * ((duty - knee) / (1 - knee)) ** gamma. ``duty`` in [0, 1]."""
    if duty <= unit.knee:
        return 0.0
    return unit.gain * ((duty - unit.knee) / (1.0 - unit.knee)) ** gamma


def adc_counts(v: float) -> int:
    """What the 12-bit ADC returns for ``v`` counts of light: rounded half up, clipped to 0..4095."""
    c = math.floor(v + 0.5)
    return 0 if c < 0 else ADC_MAX if c > ADC_MAX else c


def drift_slope_max(p: WorldParams) -> float:
    """The fastest the ambient light can change, counts per second: the sum of the two
    components' largest slopes, 2 pi drift (w1 / P + w2 / (phi P))."""
    w1, w2 = DRIFT_WEIGHTS
    return 2.0 * math.pi * p.light_drift_counts * (w1 + w2 / DRIFT_RATIO) / p.light_drift_period_s


class Light:
    """The light model: ``n_leds`` LEDs latched at their duties, one ambient light, and the
    brightness sensors' readings. O(n_leds) per reading; two draws per reading."""

    def __init__(self, params: WorldParams, seed: int, n_leds: int) -> None:
        p = self.params = params
        self._rng = Rng(seed, STREAM_LIGHT)
        u = self._rng.unit_float
        self.phases = (2.0 * math.pi * u(), 2.0 * math.pi * u())  # the drift's, first: the same for any LEDs
        self.units = tuple(LedUnit(gain=1.0 + p.light_led_gain_spread * (2.0 * u() - 1.0),
                                   knee=p.light_led_knee + p.light_led_knee_spread * (2.0 * u() - 1.0))
                           for _ in range(n_leds))
        self._duty = [0.0] * n_leds  # dark until commanded

    def latch(self, led: int, duty: float) -> None:
        """Set LED ``led`` to ``duty`` in [0, 1]; it keeps it until the next latch."""
        if not 0.0 <= duty <= 1.0:
            raise ValueError(f"LED duty {duty!r} outside [0, 1]")
        self._duty[led] = duty

    def duty(self, led: int) -> float:
        return self._duty[led]

    def ambient(self, time_ms: float) -> float:
        """The room's light at the sensor, unshaded, at simulated time ``time_ms``, counts."""
        p = self.params
        t = time_ms / 1000.0
        w1, w2 = DRIFT_WEIGHTS
        a, b = self.phases
        period = p.light_drift_period_s
        wave = (w1 * math.sin(2.0 * math.pi * t / period + a)
                + w2 * math.sin(2.0 * math.pi * t / (DRIFT_RATIO * period) + b))
        return p.light_ambient_counts + p.light_drift_counts * wave

    def shading(self, heading_rad: float) -> float:
        """The share of the ambient light a sensor keeps at this heading (1 without shading)."""
        p = self.params
        if not p.light_shade:
            return 1.0
        d = heading_rad + math.radians(p.light_sensor_deg - p.light_source_deg)
        return 1.0 - p.light_shade * (1.0 - math.cos(d)) / 2.0

    def leds(self) -> float:
        """The latched LEDs' light at the sensor, counts."""
        g = self.params.light_led_gamma
        return self.params.light_led_counts * sum(led_output(d, u, g) for d, u in zip(self._duty, self.units))

    def expected(self, time_ms: float, heading_rad: float) -> float:
        """The light at the sensor before noise and the ADC, counts."""
        return self.ambient(time_ms) * self.shading(heading_rad) + self.leds()

    def read(self, time_ms: float, heading_rad: float) -> int:
        """One brightness reading: ADC counts 0..4095, noise drawn fresh (two draws, always)."""
        return adc_counts(self.expected(time_ms, heading_rad) + self.params.light_sigma_counts * self._rng.gauss())

