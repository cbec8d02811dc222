"""The robot and experiment configs: TOML validated into the model's frozen dataclasses.

- ``robot``: the robot and experiment TOML, validated (every error names its key);
- ``world``: the world's physical parameters (the world is configured here, not modelled);
- ``naming``: the names a config may use and their C identifiers;
- ``files``: reading an input file safely (size, depth, encoding);
- ``rp2040``: the RP2040's memory map, the target every config is checked against.

The dataclasses the model consumes (``RobotConfig``, ``SkillSpec``, ``ImParams`` ...) are
``tinydsm.model.params``; this layer makes them from text.
"""
