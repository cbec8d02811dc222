"""The hardware-in-the-loop rig: the firmware in an emulated RP2040 against the world.

- ``bridge``: rp2040js (bridge.mjs, Node.js) driven from Python over pipes;
- ``testfw``: the bare test firmware (testfw/), the DSM loop with no SDK;
- ``camera``: the world seen by the camera and driven by the motors the firmware drives;
- ``faults``: what a radio link does to the bytes on the way;
- ``lockstep``: the firmware, the world and the model stepping together, compared.
"""
