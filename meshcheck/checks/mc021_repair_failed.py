"""`meshcheck fix` could not complete a repair: an engine said no, or OUT could not be written.

What it detects:
    An engine call that returned an error instead of a mesh (for example a pymeshlab filter
    raising an exception on input it cannot handle), or an output that could not be staged
    or renamed into place (a read-only folder, a full disk). The cause is in the message.
    Raised by `meshcheck fix` only, never by `meshcheck check`.

Why it matters:
    A step that did not happen must not look as if it did: the fix stops, exits 1 and writes
    nothing (a staged temporary file is removed), rather than leave a file that lacks the
    repair the user asked for.

Example:
    None ships: it depends on an engine's behaviour or on the file system, not on a fixture.

How to fix:
    Read the message. For an engine error, run `meshcheck check` on the input and repair what
    it reports first (non-manifold input breaks several engine filters), or leave out the
    failing step; for a write error, choose an OUT in a writable folder.

Options:
    None.
"""

CODE = "MC021"
NAME = "repair-failed"
SEVERITY = "error"
SUMMARY = "A repair could not complete: an engine error or an unwritable OUT (nothing written)."
