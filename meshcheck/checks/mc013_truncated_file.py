"""The file ends before the data its header promises.

What it detects:
    A binary STL shorter than its header plus the records it declares, a PLY body with fewer
    bytes or lines than its elements need, an OFF file with fewer records than its counts, a
    PLY header without `end_header`. The message gives declared and found sizes.

Why it matters:
    The typical mark of an interrupted upload or copy; what is there is not the whole part.

Example:
    `fixtures/hostile/stl_truncated.stl`.

How to fix:
    Copy or export the file again.

Options:
    None.
"""

CODE = "MC013"
NAME = "truncated-file"
SEVERITY = "error"
SUMMARY = "The file ends before the data its header declares."
