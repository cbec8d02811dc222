// bridge.mjs: an emulated RP2040 (rp2040js) driven over stdin/stdout by emulator/hil/bridge.py.
//
// One JSON object per line each way: a request {"op": ...} gets exactly one reply, {"ok": true, ...}
// or {"ok": false, "error": "..."}. A long run also writes {"beat": t_ns} once a wall second
// before its reply, so the host tells a slow run from a hung emulator (bridge.py REPLY_S).
// The emulated clock is rp2040js's virtual one: it runs only inside "run", and skips ahead
// while the core sleeps (WFI/WFE) to the next alarm, so a run is deterministic and the same
// requests give the same replies, byte for byte.
//
//   load   flash: [[address, hex], ...] written to XIP flash; bootrom: hex of the 16 KiB B1 ROM
//          or null; entry: "boot2" (PC at the flash base, as after the ROM: an SDK build) or
//          "vectors" (SP and PC from a vector table at the flash base: a bare image);
//          uart: the link's UART; motors: [[pwm_pin, dir_pin], ...]; leds: [pwm_pin, ...];
//          watch: [word, address, bytes] or null: every 32-bit store to `word` reports the
//          bytes at address, as "watch" events. Replies with ns_per_cycle, the core's clock
//   send   data: hex bytes for the link's RX, the first at at_ns (or when the previous send
//          ends), one every gap_ns: the baud's pace. A byte that finds the 32-entry FIFO full is
//          dropped, as the hardware drops it, and counted.
//   run    until_ns; stop: any of "line" (a TX newline), "motor" (a motor switched on or off),
//          "led" (an LED's PWM level changed: an "led" event with level and period), "adc" (the
//          firmware started an ADC conversion: an "adc" event with its channel; the
//          conversion waits for the "adc" request), "watch" (a store to the watched word),
//          "reset" (the watchdog reset the chip: a "watchdog_reset" event; the chip boots
//          again with its flash, REASON and scratch). Replies with what happened: events
//          (time-stamped), tx (hex), and the stop reason.
//   adc    value: the 12-bit result of the conversion the run stopped at, ready after the
//          ADC's 2 us sample time (on the emulated clock). A conversion started in a run
//          that does not stop at "adc" reads the channel's last value (0 at first).
//   read   address, length: hex of the emulated memory
//   time   the emulated clock; core: PC, sleeping, pending and enabled IRQs (for debugging)
//   quit
import { writeSync } from 'node:fs';
import { createRequire } from 'node:module';
import { createInterface } from 'node:readline';

const require = createRequire(import.meta.url);
const { RP2040, GPIOPinState } = require(process.env.TINYDSM_RP2040JS || 'rp2040js');

const FLASH_BASE = 0x10000000;
const NS_PER_CYCLE = 8; // rp2040js's core runs at 125 MHz of virtual clock
const BATCH = 256; // instructions between checks of the stop flag
const WATCHDOG = 0x40058; // rp2040js's key of the watchdog's peripheral (0x40058000)
const BEAT_MS = 1000; // wall time between a run's beats

let mcu = null;
let loaded = null; // the load request: a watchdog reset boots it again
let resetDue = false;
let resets = 0;
let stopReason = null;
let stopOn = new Set();
let events = [];
let tx = [];
let asleepNs = 0;
let instructions = 0;
let rxQueue = []; // [ns, byte] in time order
let rxAlarm = null;
let rxDropped = 0;
let rxFed = 0;
let motors = [];
let leds = [];
let adcPending = null; // the channel of a conversion waiting for its value
let watch = null;
let uart = null;

function now() {
  return mcu.clock.nanos;
}

function stop(reason) {
  if (stopOn.has(reason) && stopReason === null) stopReason = reason;
}

// A store to the watched word (the frame parser's good-frame counter): the snapshot then
// holds the frame just accepted, before anything can overwrite it.
function watchStores() {
  const [word, start, length] = watch;
  const store = mcu.writeUint32.bind(mcu);
  mcu.writeUint32 = (address, value) => {
    store(address, value);
    if (address === word) {
      events.push({ type: 'watch', t_ns: now(), data: hexOf(readBytes(start, length)) });
      stop('watch');
    }
  };
}

function warning(component, message) {
  if (events.length < 1000) events.push({ type: 'warning', t_ns: now(), text: `[${component}] ${message}` });
  if (/not implemented/.test(message) && stopReason === null) stopReason = 'fault';
}

function readBytes(address, length) {
  const out = new Uint8Array(length);
  for (let i = 0; i < length; i++) out[i] = mcu.readUint8(address + i);
  return out;
}

function hexOf(bytes) {
  return Buffer.from(bytes).toString('hex');
}

function feedNext() {
  rxAlarm = null;
  const t = now();
  while (rxQueue.length && rxQueue[0][0] <= t) {
    const [, byte] = rxQueue.shift();
    if (uart.rxFIFO.full) rxDropped++;
    else rxFed++;
    uart.feedByte(byte);
  }
  if (rxQueue.length) {
    rxAlarm = mcu.clock.createAlarm(feedNext);
    rxAlarm.schedule(rxQueue[0][0] - t);
  } else {
    events.push({ type: 'rx_done', t_ns: t });
  }
}

// A motor: its PWM pin's edges give the on-time, the PWM slice the level, the GPIO the direction.
class Motor {
  constructor(index, pwmPin, dirPin) {
    this.index = index;
    this.pin = pwmPin;
    this.dir = dirPin;
    this.channel = mcu.pwm.channels[(pwmPin >> 1) & 7];
    this.isB = (pwmPin & 1) === 1;
    this.on = false;
    this.onNs = 0;
    this.lastFallNs = 0;
    this.level = 0;
    this.top = 0;
    this.dirValue = false;
    this.dirAtOn = false;
    this.dirAtRise = false;
    this.dirChangeNs = null; // when the direction pin changed while the motor was on
    this.offAlarm = mcu.clock.createAlarm(() => this.off());
    mcu.gpio[pwmPin].addListener((state) => this.edge(state === GPIOPinState.High));
    mcu.gpio[dirPin].addListener((state) => {
      this.dirValue = state === GPIOPinState.High;
      if (this.on && this.dirChangeNs === null) this.dirChangeNs = now();
    });
  }

  periodNs() {
    const timer = this.channel.timer;
    return Math.ceil(((timer.top + 1) * timer.prescaler * 1e9) / mcu.pwm.clockFreq);
  }

  edge(high) {
    const t = now();
    if (high) {
      if (this.offAlarm.scheduled) this.offAlarm.cancel();
      this.dirAtRise = this.dirValue;
      if (!this.on) {
        this.on = true;
        this.onNs = t;
        this.dirChangeNs = null;
        this.dirAtOn = this.dirValue;
        this.level = this.isB ? this.channel.alarmB.target : this.channel.alarmA.target;
        this.top = this.channel.timer.top;
        events.push({ type: 'motor_on', motor: this.index, t_ns: t, level: this.level, top: this.top,
                      dir: this.dirValue });
        stop('motor');
      }
    } else if (this.on) {
      this.lastFallNs = t;
      // low for a whole period (plus a cycle) with no rising edge: the motor is off
      this.offAlarm.schedule(this.periodNs() + NS_PER_CYCLE);
    }
  }

  off() {
    this.on = false;
    // A direction change within the last period is the stop itself: a firmware that sets the
    // direction before the level lets the slice finish one pulse the other way (reversed_tail).
    const changed = this.dirChangeNs !== null;
    const tail = changed && this.lastFallNs - this.dirChangeNs <= this.periodNs();
    events.push({ type: 'motor_off', motor: this.index, t_ns: this.lastFallNs, on_ns: this.lastFallNs - this.onNs,
                  dir_changed: changed && !tail, reversed_tail: tail && this.dirAtRise !== this.dirAtOn });
    stop('motor');
  }
}

// An LED: its PWM slice's level and period, reported whenever the pin shows a new one. A slice
// takes a new level only at its wrap; the pin then rises (or falls, from always on), and the
// level read there is the one it now drives. A level of 0 shows no edge once the pin was low:
// a whole period (and a cycle) low with no rising edge says it.
class Led {
  constructor(index, pin) {
    this.index = index;
    this.channel = mcu.pwm.channels[(pin >> 1) & 7];
    this.isB = (pin & 1) === 1;
    this.level = 0;
    this.top = null;
    this.darkAlarm = mcu.clock.createAlarm(() => this.check());
    mcu.gpio[pin].addListener((state) => {
      if (this.darkAlarm.scheduled) this.darkAlarm.cancel();
      if (state !== GPIOPinState.High) this.darkAlarm.schedule(this.periodNs() + NS_PER_CYCLE);
      this.check();
    });
  }

  periodNs() {
    const timer = this.channel.timer;
    return Math.ceil(((timer.top + 1) * timer.prescaler * 1e9) / mcu.pwm.clockFreq);
  }

  check() {
    const level = this.isB ? this.channel.alarmB.target : this.channel.alarmA.target;
    const top = this.channel.timer.top;
    if (level === this.level && top === this.top) return;
    this.level = level;
    this.top = top;
    events.push({ type: 'led', led: this.index, t_ns: now(), level, top });
    stop('led');
  }
}

// The ADC: a conversion stops the run when asked, and its value comes from the host ("adc").
function adcRead(channel) {
  const adc = mcu.adc;
  adc.currentChannel = channel;
  if (stopOn.has('adc')) {
    adcPending = channel;
    events.push({ type: 'adc', channel, t_ns: now() });
    stop('adc');
  } else {
    adc.sampleAlarm.schedule(adc.sampleTime * 1000);
  }
}

function adcValue(req) {
  if (adcPending === null) throw new Error('no ADC conversion is waiting for a value');
  const adc = mcu.adc;
  adc.channelValues[adcPending] = req.value & 0xfff;
  adcPending = null;
  adc.sampleAlarm.schedule(adc.sampleTime * 1000);
  return {};
}

// The chip as the load request describes it: at power-on on a fresh clock, after a watchdog
// reset on `clock` with the old chip's `flash`.
function boot(req, clock, flash) {
  mcu = clock ? new RP2040(clock) : new RP2040();
  if (req.bootrom) {
    const rom = Buffer.from(req.bootrom, 'hex');
    mcu.loadBootrom(new Uint32Array(rom.buffer, rom.byteOffset, rom.length / 4));
  }
  if (flash) mcu.flash.set(flash);
  else for (const [address, hex] of req.flash) mcu.flash.set(Buffer.from(hex, 'hex'), address - FLASH_BASE);
  if (req.entry === 'vectors') {
    mcu.core.SP = mcu.readUint32(FLASH_BASE);
    mcu.core.PC = mcu.readUint32(FLASH_BASE + 4) & ~1;
  } else {
    mcu.core.PC = FLASH_BASE;
  }
  // rp2040js logs to the console, which is this protocol's stdout: keep its words for the replies
  // instead, and stop a run whose core executes what is no instruction (a runaway PC).
  mcu.logger = {
    debug() {}, info() {},
    warn(component, message) { warning(component, message); },
    error(component, message) { warning(component, message); throw new Error(`[${component}] ${message}`); },
  };
  mcu.onBreak = (code) => {
    // rp2040js calls it with the PC past the instruction's first halfword: its address is 2 less
    events.push({ type: 'break', t_ns: now(), code, pc: mcu.core.PC - 2 });
    stopReason = 'break';
  };
  // rp2040js leaves the watchdog's reset to its user, and its alarm fires again and again at
  // the same instant: stop it, and reset the chip between two instructions (watchdogReset).
  const dog = mcu.peripherals[WATCHDOG];
  dog.onWatchdogTrigger = () => {
    dog.alarm.enable = false;
    dog.timer.enable = false;
    resetDue = true;
  };
  uart = mcu.uart[req.uart];
  uart.onByte = (byte) => {
    tx.push(byte);
    if (byte === 10) stop('line');
  };
  motors = req.motors.map(([pwm, dir], k) => new Motor(k, pwm, dir));
  leds = (req.leds || []).map((pin, k) => new Led(k, pin));
  mcu.adc.onADCRead = adcRead;
  adcPending = null;
  watch = req.watch || null;
  if (watch) watchStores();
  rxAlarm = null;
  if (rxQueue.length) {
    rxAlarm = mcu.clock.createAlarm(feedNext);
    rxAlarm.schedule(Math.max(0, rxQueue[0][0] - now()));
  }
}

function load(req) {
  loaded = req;
  rxQueue = [];
  boot(req);
  return { ns_per_cycle: NS_PER_CYCLE };
}

// The watchdog's reset, as the RP2040 does it (datasheet 4.7): everything but the oscillators
// is reset (the SDK's watchdog_enable selects that in PSM WDSEL); the watchdog keeps its REASON
// and its scratch registers, where the SDK's watchdog_enable_caused_reboot looks; flash keeps
// the image. rp2040js's own reset() would erase flash, so a fresh chip is built instead, on a
// clock that goes on from the reset's instant. Pins go low: a motor that was on is off now.
function watchdogReset() {
  resetDue = false;
  const old = mcu;
  const dog = old.peripherals[WATCHDOG];
  const t = now();
  for (const m of motors) {
    if (m.offAlarm.scheduled) m.offAlarm.cancel();
    if (m.on) m.off();
  }
  for (const l of leds) {
    if (l.darkAlarm.scheduled) l.darkAlarm.cancel();
    if (l.level !== 0) events.push({ type: 'led', led: l.index, t_ns: t, level: 0, top: l.top });
  }
  const clock = new old.clock.constructor(); // rp2040js's SimulationClock (not exported)
  clock.nanosCounter = t;
  boot(loaded, clock, old.flash);
  const fresh = mcu.peripherals[WATCHDOG];
  fresh.reason = dog.reason;
  fresh.scratchData.set(dog.scratchData);
  resets++;
  events.push({ type: 'watchdog_reset', t_ns: t, reason: dog.reason, scratch: Array.from(dog.scratchData) });
  stop('reset');
}

function send(req) {
  const data = Buffer.from(req.data, 'hex');
  const last = rxQueue.length ? rxQueue[rxQueue.length - 1][0] + req.gap_ns : 0;
  const start = Math.max(req.at_ns ?? 0, last, now());
  for (let i = 0; i < data.length; i++) rxQueue.push([start + i * req.gap_ns, data[i]]);
  if (!rxAlarm && rxQueue.length) {
    rxAlarm = mcu.clock.createAlarm(feedNext);
    rxAlarm.schedule(rxQueue[0][0] - now());
  }
  return { start_ns: start, end_ns: start + Math.max(0, data.length - 1) * req.gap_ns };
}

function run(req) {
  const until = req.until_ns;
  let { core, clock } = mcu;
  stopOn = new Set(req.stop || []);
  stopReason = null;
  events = [];
  tx = [];
  let beat = Date.now();
  while (stopReason === null) {
    const t = clock.nanos;
    if (Date.now() - beat >= BEAT_MS) {
      beat = Date.now();
      writeSync(1, `{"beat": ${t}}\n`); // at once: the run blocks the event loop
    }
    if (t >= until) {
      stopReason = 'until';
      break;
    }
    if (core.waiting) {
      // asleep: skip to the next alarm (one due now is run at once), or to the end with none
      let d = clock.nextAlarm ? Math.max(0, clock.nanosToNextAlarm) : until - t;
      if (t + d > until) d = until - t;
      clock.tick(d);
      asleepNs += d;
    } else {
      for (let i = 0; i < BATCH && stopReason === null && !core.waiting && !resetDue; i++) {
        clock.tick(core.executeInstruction() * NS_PER_CYCLE);
        instructions++;
      }
    }
    if (resetDue) {
      watchdogReset();
      ({ core, clock } = mcu);
    }
  }
  return { t_ns: clock.nanos, stop: stopReason, events, tx: hexOf(tx), asleep_ns: asleepNs,
           rx_fed: rxFed, rx_dropped: rxDropped, rx_pending: rxQueue.length, watchdog_resets: resets };
}

const OPS = {
  load,
  send,
  run,
  adc: adcValue,
  read: (req) => ({ data: hexOf(readBytes(req.address, req.length)) }),
  time: () => ({ t_ns: now(), asleep_ns: asleepNs, watchdog_resets: resets }),
  core: () => ({ pc: mcu.core.PC, waiting: mcu.core.waiting, pending: mcu.core.pendingInterrupts,
                 enabled: mcu.core.enabledInterrupts, primask: mcu.core.PM, ipsr: mcu.core.IPSR }),
};

const rl = createInterface({ input: process.stdin, terminal: false });
rl.on('line', (line) => {
  let reply;
  try {
    const req = JSON.parse(line);
    if (req.op === 'quit') {
      process.exit(0);
    }
    const op = OPS[req.op];
    if (!op) throw new Error(`unknown op ${req.op}`);
    if (req.op !== 'load' && mcu === null) throw new Error('nothing loaded');
    reply = { ok: true, ...op(req) };
  } catch (err) {
    reply = { ok: false, error: String(err && err.message ? err.message : err) };
  }
  process.stdout.write(JSON.stringify(reply) + '\n');
});
rl.on('close', () => process.exit(0));
// SIGINT and SIGTERM keep Node's default: the process ends at once, even inside a long run.
