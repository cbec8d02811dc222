"""The robot's ``[pins]`` table: where the firmware's link UART, actuators and sensors are wired on
the RP2040.

Each [sas] actuator and sensor takes the pins of its driver: a ``motor`` an H-bridge (a PWM
GPIO and a direction GPIO), an ``led`` a PWM GPIO, a sensor whose type's source is ``adc`` an
ADC input (GPIO 26..29), one whose source is ``uart`` the pose link (``uart_tx``/``uart_rx``).
Validated into ``Wiring`` (the model's ``PinMap`` and the LEDs' and ADC inputs' pins); every
error names its key.
"""

from __future__ import annotations

from dataclasses import dataclass

from tinydsm.model.errors import ConfigError
from tinydsm.model.params import MotorPins, PinMap
from tinydsm.model.sas_types import SensorType

from .tables import Table

__all__ = ["parse_pins", "Wiring", "GPIO_COUNT", "UART_PINS", "ADC_PINS", "ADC_BITS", "DEFAULT_MOTORS", "BAUDS",
           "DRIVERS", "pwm_channel", "LED_DEFAULT_PINS", "ADC_DEFAULT_PINS"]

#: GPIOs of the RP2040: GPIO0..GPIO29.
GPIO_COUNT = 30
#: The GPIOs whose function 2 is each UART's TX and RX (the RP2040 datasheet's GPIO function
#: table, section 2.19.2): the only pins a UART instance can drive. CTS/RTS are not used.
UART_PINS = {0: {"tx": (0, 12, 16, 28), "rx": (1, 13, 17, 29)},
             1: {"tx": (4, 8, 20, 24), "rx": (5, 9, 21, 25)}}
#: The GPIOs with an ADC input: GPIO 26 + n is ADC input n (datasheet 4.9.1); the fifth input is
#: the temperature sensor, no pin. The ADC converts to 12 bits.
ADC_PINS = (26, 27, 28, 29)
ADC_BITS = 12
#: Motors that get default pins (PWM 2 + 2k, direction 3 + 2k); the firmware drives any
#: number, one dsm_command each, a motor past these with the pins [pins] gives it.
DEFAULT_MOTORS = 2
BAUDS = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)
#: The firmware's driver of each actuator type, by the type's name, and the pins it takes.
#: An actuator of another type (a user's [types]) has no driver: generate leaves it out.
DRIVERS = {"motor": ("pwm", "dir"), "led": ("pwm",)}
#: The k-th LED's and ADC sensor's default GPIO (past the motors' 2..5; GPIO 29 is the Pico
#: board's VSYS/3 sense, so no ADC sensor defaults to it). Beyond these, the pins are required.
LED_DEFAULT_PINS = (6, 7, 8, 9)
ADC_DEFAULT_PINS = (26, 27, 28)


@dataclass(frozen=True, kw_only=True)
class Wiring(PinMap):
    """The ``[pins]`` table: the link and motors (PinMap), and the LEDs and ADC sensors."""

    #: (actuator, PWM GPIO) of the [sas] actuators of type 'led', in [sas] order
    leds: tuple[tuple[str, int], ...] = ()
    #: (sensor, GPIO of its ADC input) of the [sas] sensors whose source is 'adc', in [sas] order
    adcs: tuple[tuple[str, int], ...] = ()
    #: (sensor, its type's source: 'uart' or 'adc') of every [sas] sensor of a known type
    sources: tuple[tuple[str, str], ...] = ()


def pwm_channel(pin: int) -> str:
    """The PWM slice and channel a GPIO's function 4 drives: GPIO n is slice (n >> 1) & 7,
    channel A for even n, B for odd (datasheet 4.5.2), so GPIO n and n + 16 are one output."""
    return f"{(pin >> 1) & 7}{'AB'[pin & 1]}"


def _gpio(t: Table, k: str, default: int | None) -> int:
    return t.integer(k, ... if default is None else default, lo=0, hi=GPIO_COUNT - 1)


def _adc_domain(where: str, sensor: SensorType) -> None:
    """An ADC sensor's packet is one Q16.16 field of ADC counts: its range must hold 0..4095."""
    full = ((1 << ADC_BITS) - 1) << 16
    f = sensor.packet[0]
    if len(sensor.packet) != 1 or f.format != "q16" or not f.lo <= 0 < full <= f.hi:
        raise ConfigError(where, sensor.name, f"is read on the ADC: its type's packet must be one q16 field "
                                              f"whose range holds the {ADC_BITS}-bit counts 0..{(1 << ADC_BITS) - 1}")


def parse_pins(t: Table, actuators: tuple[tuple[str, str | None], ...],
               sensors: tuple[tuple[str, SensorType | None], ...] = ()) -> Wiring:
    """The ``[pins]`` table for a body with ``actuators`` (name, KG type) and ``sensors``
    (name, sensor type; None when unknown: the KG check refuses it), in [sas] order. O(pins).

    Entries: ``<motor> = { pwm = P, dir = D }`` (the first DEFAULT_MOTORS default to PWM 2 + 2k
    and direction 3 + 2k), ``<led> = { pwm = P }`` (LED_DEFAULT_PINS), ``<sensor> = { adc = A }``
    for a sensor read on the ADC (ADC_DEFAULT_PINS); an actuator or sensor past the defaults
    gets no pins unless given (generate refuses it). Raises ConfigError naming the key: a pin
    outside GPIO 0..29, a UART pin its instance cannot drive (UART_PINS), an ADC input on a pin
    that has none (ADC_PINS), two PWM pins on one slice channel, an unknown key, an entry for an
    actuator with no driver or a sensor on the link, a pin used twice.
    """
    defaults = PinMap()
    board = t.get("board", defaults.board, (str,))
    if not board or not all(c.isascii() and (c.isalnum() or c in "_-") for c in board):
        raise ConfigError(t.key("board"), board, "must be a Pico SDK board name (letters, digits, _ and -)")
    uart = t.integer("uart", defaults.uart, lo=0, hi=1)
    used: dict[int, str] = {}
    channels: dict[str, tuple[str, int]] = {}

    def claim(key: str, pin: int) -> int:
        if pin in used:
            raise ConfigError(key, pin, f"GPIO {pin} is already used by {used[pin]}")
        used[pin] = key
        return pin

    def claim_pwm(key: str, pin: int) -> int:
        ch = pwm_channel(pin)
        if ch in channels:
            other, at = channels[ch]
            raise ConfigError(key, pin, f"GPIO {pin} is PWM output {ch}, already {other}'s (GPIO {at}): "
                                        f"GPIO n and n + 16 are one output")
        channels[ch] = (key, pin)
        return claim(key, pin)

    link = {}
    for side in ("tx", "rx"):
        key = f"uart_{side}"
        pin = _gpio(t, key, UART_PINS[uart][side][0])
        if pin not in UART_PINS[uart][side]:
            allowed = ", ".join(map(str, UART_PINS[uart][side]))
            raise ConfigError(t.key(key), pin, f"UART{uart} {side.upper()} is on GPIO {allowed} only")
        link[key] = claim(t.key(key), pin)
    baud = t.integer("baud", defaults.baud, lo=BAUDS[0], hi=BAUDS[-1])
    if baud not in BAUDS:
        raise ConfigError(t.key("baud"), baud, f"must be one of {', '.join(map(str, BAUDS))}")
    types = dict(actuators)
    sources = {s: (st.source if st is not None else None) for s, st in sensors}
    for k in t.data:
        if k in t.used or types.get(k) in DRIVERS or sources.get(k) == "adc":
            continue
        if k in types:
            raise ConfigError(t.key(k), t.data[k], f"is an actuator of type '{types[k]}', which the firmware "
                                                    f"has no driver for ({', '.join(DRIVERS)})")
        if k in sources and sources[k] is None:
            t.used.add(k)  # a sensor of an unknown type: the KG check names it
        elif k in sources:
            raise ConfigError(t.key(k), t.data[k], "is a sensor on the pose link: its pins are uart_tx and uart_rx")
        else:
            names = ", ".join([a for a, _ in actuators] + [s for s, _ in sensors]) or "none"
            raise ConfigError(t.key(k), t.data[k], f"is not a key of [pins] or an actuator or sensor of [sas] ({names})")
    motors, leds, adcs = [], [], []
    for name, kind in actuators:
        n = len(motors) if kind == "motor" else len(leds)
        defaulted = DEFAULT_MOTORS if kind == "motor" else len(LED_DEFAULT_PINS)
        if kind not in DRIVERS or (name not in t.data and n >= defaulted):
            continue
        m = t.table(name)
        if kind == "motor":  # past the defaults, both keys are required: no pin is chosen for the user
            pwm, dir_ = (2 + 2 * n, 3 + 2 * n) if n < DEFAULT_MOTORS else (None, None)
            motors.append((name, MotorPins(pwm=claim_pwm(m.key("pwm"), _gpio(m, "pwm", pwm)),
                                           dir=claim(m.key("dir"), _gpio(m, "dir", dir_)))))
        else:
            default = LED_DEFAULT_PINS[n] if n < len(LED_DEFAULT_PINS) else None
            leds.append((name, claim_pwm(m.key("pwm"), _gpio(m, "pwm", default))))
        m.done()
    for name, st in sensors:
        if st is None or st.source != "adc" or (name not in t.data and len(adcs) >= len(ADC_DEFAULT_PINS)):
            continue
        s = t.table(name)
        default = ADC_DEFAULT_PINS[len(adcs)] if len(adcs) < len(ADC_DEFAULT_PINS) else None
        pin = _gpio(s, "adc", default)
        if pin not in ADC_PINS:
            raise ConfigError(s.key("adc"), pin, f"GPIO {pin} has no ADC input: only GPIO "
                                                 f"{ADC_PINS[0]}-{ADC_PINS[-1]} have one")
        _adc_domain(f"kg.sensors.{name}", st)
        adcs.append((name, claim(s.key("adc"), pin)))
        s.done()
    t.done()
    return Wiring(board=board, uart=uart, baud=baud, motors=tuple(motors), leds=tuple(leds), adcs=tuple(adcs),
                  sources=tuple((n, st.source) for n, st in sensors if st is not None), **link)
