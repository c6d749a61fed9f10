"""`meshcheck fix`: named repair steps, delegated surgery, and a proof by re-checking the output.

The readers in `meshcheck.io` see the file as written and carry no attributes, so this package
adds what a repair needs on top: an attribute-aware load (OBJ texture coordinates, normals and
groups per corner, PLY vertex properties, STL attribute bytes), a mesh state whose corner data
travel with their corners through every step, writers that replace OUT atomically, engines
(pymeshlab, manifold3d) run in a child process under time and memory limits, and the proof:
every check of the catalogue on the input and on the written bytes, diffed per code.

Importing this package (and `meshcheck.cli.fix`) loads neither numpy nor an engine, so
`meshcheck --version` stays fast; the modules that do are imported when `fix` runs.
"""

from __future__ import annotations
