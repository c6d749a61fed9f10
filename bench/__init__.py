"""Benchmark harness for meshcheck: `python -m bench` (see `python -m bench --help`).

It lives beside the package, not inside it, because it times meshcheck as users run it — a
separate process on a file — against its peers (ADMesh, trimesh, pymeshlab, Open3D) and a
read-only floor, on generated meshes whose right answers are known. Only stdlib and numpy are
needed to run it; each peer is used only when it is installed.
"""
