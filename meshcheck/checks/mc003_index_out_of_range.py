"""A face refers to a vertex that does not exist.

What it detects:
    OBJ index 0, an index above the vertex count, a negative (relative) index reaching before
    the first vertex; a PLY or OFF index outside 0..V-1. The message names the line or face
    record and the valid range.

Why it matters:
    Other tools crash, wrap the index around or silently drop the face; the shape they then
    show is not the one in the file.

Example:
    `fixtures/hostile/obj_index_zero.obj`, `fixtures/hostile/off_index_out_of_range.off`.

How to fix:
    Re-export; an out-of-range index means the writer lost track of its vertex list.
    `meshcheck fix` does not guess what the face meant.

Options:
    None.
"""

CODE = "MC003"
NAME = "index-out-of-range"
SEVERITY = "error"
SUMMARY = "A face refers to a vertex index that does not exist."
