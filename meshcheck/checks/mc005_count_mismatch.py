"""The header's declared counts differ from what the file holds.

What it detects:
    A binary STL whose triangle count field disagrees with its size (meshcheck reads what
    the size holds when that is unambiguous and says so), a PLY or OFF header whose vertex or
    face counts differ from the records found.

Why it matters:
    Readers that trust the header read garbage past the end or stop early; a count field
    that lies is the mark of a buggy or interrupted writer.

Example:
    `fixtures/hostile/stl_wrong_count.stl`.

How to fix:
    Re-export, or let `meshcheck fix` write the file again (its writer sets the counts).

Options:
    None.
"""

from collections.abc import Iterator

from meshcheck.checks.base import Context
from meshcheck.model import Diagnostic

CODE = "MC005"
NAME = "count-mismatch"
SEVERITY = "warning"
SUMMARY = "Declared counts in the header differ from the records found."


def run(ctx: Context) -> Iterator[Diagnostic]:
    source = ctx.mesh.source
    for key in sorted(source.declared):
        declared, found = source.declared[key], source.found.get(key)
        if found is not None and declared != found:
            yield Diagnostic(
                abs(declared - found),
                f"header declares {declared} {key}, the file holds {found}; read {found}",
            )
