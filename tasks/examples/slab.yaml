# A task from a scanned mesh: a 1.5 m x 0.8 m slab, 36 mm thick, decimated to 400 triangles
# (millimetres), filled solid: one perimeter and a zig-zag raster at the bead pitch, crossed
# from layer to layer. Six 6 mm layers.
name: slab
source:
  kind: mesh
  file: slab.stl              # relative to this file
  unit: mm                    # the STL's numbers are millimetres
  centre_xy: true             # the slab's middle at placement.xyz_m
  pattern: {kind: area_fill}  # pitch: the bead width; 45 deg raster, turned 90 deg on odd layers
