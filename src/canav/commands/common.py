"""Option parsing shared by the sub-commands."""
from __future__ import annotations

import json

import click

from canav.errors import InputError
from canav.grid import Cell


def parse_cell_option(value: str | None, name: str) -> Cell | None:
    """``"IX,IY"`` -> Cell."""
    if value is None:
        return None
    parts = value.replace(" ", "").split(",")
    try:
        ix, iy = (int(p) for p in parts)
    except ValueError:
        raise InputError(f"{name}: expected IX,IY (two whole numbers), got {value!r}") from None
    return Cell(ix, iy)


def echo_json(obj) -> None:
    click.echo(json.dumps(obj, indent=2, allow_nan=False))


model_option = click.option("--model", type=click.Choice(["behring", "oliveira"]), default=None,
                            help="Planner model (default: the scenario's, else behring).")
