- id: meshcheck
  name: meshcheck
  description: Check staged meshes (STL, OBJ, PLY, OFF, 3MF, glTF) for holes, non-manifold edges and orientation.
  entry: meshcheck check --no-cache -q --force-exclude
  language: python
  files: (?i)\.(stl|obj|ply|off|3mf|glb|gltf)$
  require_serial: false
