"""``python -m pyafx``: the ``pyafx`` command."""

from pyafx.cli.main import main

if __name__ == "__main__":  # pragma: no cover
    main(prog_name="pyafx")
