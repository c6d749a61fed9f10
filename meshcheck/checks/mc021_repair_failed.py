"""A repair engine refused the mesh with an error during `meshcheck fix`.

What it detects:
    An engine call that returned an error instead of a mesh (for example a pymeshlab filter
    raising an exception on input it cannot handle). The engine's own words are in the
    message. Raised by `meshcheck fix` only, never by `meshcheck check`.

Why it matters:
    A step that did not happen must not look as if it did: the fix stops, exits 1 and writes
    nothing, rather than write a file that lacks the repair the user asked for.

Example:
    None ships: it depends on an engine's behaviour, not on a fixture meshcheck can promise.

How to fix:
    Read the engine's message; run `meshcheck check` on the input and repair what it reports
    first (non-manifold input breaks several engine filters), or leave out the failing step.

Options:
    None.
"""

CODE = "MC021"
NAME = "repair-failed"
SEVERITY = "error"
SUMMARY = "A repair engine returned an error instead of a mesh (meshcheck fix; nothing written)."
