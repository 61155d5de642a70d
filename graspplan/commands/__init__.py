"""Subcommands of the ``graspplan`` CLI, one module each (see :mod:`graspplan.cli`)."""
