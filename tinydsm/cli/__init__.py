"""The ``tinydsm`` command line: ``main`` (the entry point) and one module per subcommand in ``commands``."""
