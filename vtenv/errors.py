"""The error of bad user input shared by the ``vtenv`` command and the library it calls.

:class:`InputError` names the argument (the command-line option it came from), the value and what
was expected; ``vtenv`` turns it into exit code 2 with that one line. It lives outside
:mod:`vtenv.cli` so that the library (the contact study, :mod:`agents`) raises it without
importing the command line.
"""

from __future__ import annotations


class InputError(Exception):
    """Bad user input: exit code 2 with ``argument OPTION VALUE: what was expected``."""

    def __init__(self, option: str, value: object, expected: str):
        super().__init__(f"argument {option} {str(value)!r}: {expected}")


__all__ = ["InputError"]
