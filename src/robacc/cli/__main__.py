"""``python -m robacc.cli``: the command line, as the ``robacc`` script runs it."""

from robacc.cli import main

__all__: list[str] = []

if __name__ == "__main__":
    main()
