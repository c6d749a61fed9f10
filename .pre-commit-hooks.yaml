- id: meshcheck
  name: meshcheck
  description: Check staged meshes (STL, OBJ, PLY, OFF) for holes, non-manifold edges and orientation.
  entry: meshcheck check --no-cache -q --force-exclude
  language: python
  files: (?i)\.(stl|obj|ply|off)$
  require_serial: false
