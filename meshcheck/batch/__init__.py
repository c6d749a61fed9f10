"""Running many files: discovery, config files, supervised workers (local or Dask), the result
cache and the baseline. Nothing here formats output or measures a mesh."""
