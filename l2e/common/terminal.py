"""What the commands print: one console setup and one way to round numbers for people."""

from __future__ import annotations

import math

PIPED_WIDTH = 200
"""columns of a table written to a pipe or file: rich would otherwise cut it at 80"""


def console():
    """A rich Console that keeps whole tables when the output is not a terminal."""
    from rich.console import Console

    probe = Console()
    return probe if probe.is_terminal else Console(width=PIPED_WIDTH)


def human(value, digits: int = 4) -> str:
    """A value as a person reads it: floats to `digits` significant digits (11.010000000000002
    -> 11.01), None and NaN as "-", lists element-wise."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float):
        return "-" if math.isnan(value) else f"{value:.{digits}g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(human(v, digits) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {human(v, digits)}" for k, v in value.items()) + "}"
    return str(value)
