"""The ``robacc`` command line: each command parses its options, makes one library call and prints.

The commands live in one module per group (robots, study, analyses, calibration, thesis) and are
imported when they run: ``robacc --help`` lists them from a table, without loading numpy. What a
command prints or writes is laid out by :mod:`robacc.report.text`. A user's mistake (an
:class:`~robacc.exceptions.InputError`) is printed as one line on stderr and exits with status 2,
without a traceback.
"""

from __future__ import annotations

from robacc.cli._common import main

__all__ = ["main"]

if __name__ == "__main__":  # pragma: no cover
    main()
