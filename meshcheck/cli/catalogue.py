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


@click.command()
@click.option(
    "--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True
)
def printers(fmt: str) -> None:
    """List the printer profiles `--printer` names, with the values print readiness
    (MC601-MC605) holds a part to; `--min-wall`, `--max-overhang`, `--build-volume` and a
    config `[printer]` table replace single values."""
    from dataclasses import asdict

    from meshcheck.printers import PROFILES

    if fmt == "json":
        import json

        click.echo(json.dumps([asdict(p) for p in PROFILES.values()], indent=2, ensure_ascii=False))
        return

    def mm(value: float | None) -> str:
        return "—" if value is None else f"{value:g} mm"

    for p in PROFILES.values():
        volume = "—" if p.build_volume is None else " × ".join(f"{v:g}" for v in p.build_volume)
        overhang = "not judged" if p.max_overhang is None else f"{p.max_overhang:g}° from vertical"
        click.echo(f"{p.name}  {p.summary} [{p.process}]")
        click.echo(f"  min wall {mm(p.min_wall)} (MC601; below {mm(p.unprintable_wall)}: error)")
        click.echo(f"  max overhang {overhang} (MC602)")
        click.echo(f"  build volume {volume} mm (MC603)")
        click.echo(
            f"  trapped cavities {'reported' if p.trapped_cavities else 'not judged'} (MC605)"
        )
