"""`meshcheck rules` and `meshcheck explain`: the check catalogue, printed from the check
modules themselves (numpy is never imported)."""

from __future__ import annotations

import sys

import click

from meshcheck.model import ExitCode


@click.command()
@click.option(
    "--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True
)
def rules(fmt: str) -> None:
    """List the check catalogue: code, name, default severity, summary."""
    from meshcheck.checks import ALL

    if fmt == "json":
        import json

        data = [
            {
                "code": c.code,
                "name": c.name,
                "severity": c.severity.label,
                "summary": c.summary,
                "fixable": c.fixable or None,
                "options": list(c.options),
            }
            for c in ALL
        ]
        click.echo(json.dumps(data, indent=2, ensure_ascii=False))
        return
    for c in ALL:
        click.echo(f"{c.code}  {c.name:<24} {c.severity.label:<8} {c.summary}")


@click.command()
@click.argument("code")
def explain(code: str) -> None:
    """Print the full documentation of one check (by code or name)."""
    from meshcheck.checks import lookup, nearest

    found = lookup(code)
    if found is None:
        hint = ", ".join(nearest(code)) or "see `meshcheck rules`"
        click.echo(f"meshcheck: unknown check {code!r}; nearest: {hint}", err=True)
        sys.exit(int(ExitCode.USAGE))
    click.echo(f"{found.code} {found.name} (default severity: {found.severity.label})\n")
    click.echo(found.doc)
    if found.fixable:
        click.echo(f"\nmeshcheck fix step: {found.fixable}")
