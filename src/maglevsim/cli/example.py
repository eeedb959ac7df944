"""``maglevsim example NAME``: print a commented case file to start from."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import click

from .._version import __version__
from ..errors import check_choice
from ..model import presets

__all__ = ["example_command", "example_toml", "EXAMPLES"]

#: ``maglevsim example NAME``: name -> (case factory, one-line description)
EXAMPLES: dict[str, tuple[Callable[[], Any], str]] = {
    "default": (lambda: presets.cai_chen_corrected(n_cars=2, n_magnets=8),
                "the shipped default case: Cai & Chen's Table 1 corrected (k_p = 1.45e6, "
                "k_s = k_v = 2.26e5 N/m; as printed it is no vehicle), 2 cars x 8 magnets, "
                "simply supported 25 m spans"),
    "two-span": (lambda: presets.cai_chen(n_cars=2, n_magnets=8, guideway="two-span"),
                 "Table 1 as printed, 2 cars x 8 magnets, on two-span continuous units "
                 "(2 x 25 m)"),
    "corrected": (lambda: presets.cai_chen_corrected(n_cars=2, n_magnets=8),
                  "Table 1 with its inferred exponent slips fixed (k_p = 1.45e6, k_s = k_v "
                  "= 2.26e5 N/m; an inference, not the paper's values), 2 cars x 8 magnets, "
                  "single spans"),
}


def example_toml(name: str) -> str:
    """The commented case file of ``maglevsim example NAME``."""
    from ..config.case import case_to_toml

    factory, description = EXAMPLES[check_choice("NAME", name, EXAMPLES)]
    case = factory()
    words = f"maglevsim example case {name!r}: {description}.".split()
    lines, line = [], "#"
    for word in words:
        if len(line) + 1 + len(word) > 95:
            lines.append(line)
            line = "#"
        line += " " + word
    lines.append(line)
    lines += [
        "#",
        f"# Written by maglevsim {__version__}: maglevsim example {name} > {name}.toml",
        "# Every value is explicit (SI units; per-magnet values are those of ONE magnet). Edit",
        "# it, then:",
        f"#   maglevsim run {name}.toml --speed-ratio 0.5",
        f"#   maglevsim sweep {name}.toml --speed-ratio 0.05:1:20 --out {name}-sweep.nc",
        "# A case file may also start from a preset: preset = \"cai-chen\" with a",
        "# [preset_options] table (n_cars, n_magnets, guideway), values below overriding it.",
        "",
    ]
    return "\n".join(lines) + "\n" + case_to_toml(case)


@click.command("example")
@click.argument("name", metavar="NAME")
def example_command(name: str) -> None:
    """Print a commented case file to stdout; NAME is one of: default, two-span, corrected.

    \b
    Example:
      maglevsim example two-span > two-span.toml
    """
    click.echo(example_toml(name), nl=False)
