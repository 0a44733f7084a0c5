"""Layer 9, the command line: :mod:`pyafx.cli.main` is the ``pyafx`` group and its error
policy; every subcommand lives in :mod:`pyafx.cli.commands`, one module per command.
"""
