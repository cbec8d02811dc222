"""The hardware-in-the-loop rig: the firmware in an emulated RP2040 against the world.

- ``bridge``: rp2040js (bridge.mjs, Node.js) driven from Python over pipes;
- ``faults``: what a radio link does to the bytes on the way;
- ``lockstep``: the firmware, the world and the model stepping together, compared.

The world it runs against is ``tinydsm.sim.camera``; the firmware it runs is built by
``tinydsm.toolchain.sdk_build`` (Pico SDK) or ``tinydsm.toolchain.testfw`` (bare test firmware).
"""
