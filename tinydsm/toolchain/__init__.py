"""The runtime built and checked: host and target builds, the image's checks, the C API, verify.

- ``native_build``, ``native``, ``native_store``: the runtime as a cffi module, the C++ agent
  behind the ``Agent`` interface and its snapshot store behind the ``Store`` one (their cache:
  tinydsm.config.build_cache);
- ``target_build``, ``target``, ``target_agent``, ``structs``, ``cycles``, ``step_costs``: the
  runtime as a bare RP2040 image, run as Cortex-M0+ code in unicorn, its cycles and stack;
- ``elf``, ``armv6m``, ``stack_bound``: the image's checks (ARMv6-M only, no heap, sizes, stack);
- ``c_api``: the C API's prototypes, parsed from its header;
- ``verify``: the lockstep check of the model against the C++ agent and the target;
- ``sdk_build``, ``testfw``: the firmware builds the emulated board runs (Pico SDK, bare).
"""
