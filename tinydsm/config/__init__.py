"""The robot and experiment configs: TOML validated into the model's frozen dataclasses.

- ``robot``: the robot TOML and its KG, validated (every error names its key);
- ``pins``: the robot's ``[pins]`` table (the link UART, the motors' GPIOs);
- ``experiment``: the experiment TOML (length, seed, payload events, health scope);
- ``tables``: a config's TOML document read safely, and its tables key by key;
- ``world``: the world's physical parameters (the world is configured here, not modelled);
- ``naming``: the names a config may use and their C identifiers;
- ``files``: reading an input file safely (size, depth, encoding);
- ``rp2040``: the RP2040's memory map, the target every config is checked against.

The dataclasses the model consumes (``RobotConfig``, ``SkillSpec``, ``ImParams`` ...) are
``tinydsm.model.params``; this layer makes them from text.
"""
