# A task from slicer G-code (PrusaSlicer's dialect, with arc fitting): a 0.6 m x 0.4 m
# rounded-rectangle wall, two perimeters, two layers. Travel moves between the perimeters are
# kept and flagged as not extruding; the purge line before the first layer is left out.
name: rounded_wall
source:
  kind: gcode
  file: rounded_wall.prusaslicer.gcode
  first_travel: drop          # the first layer starts at its first extrusion, not at the purge line's end
  truncated: refuse           # a file cut short is refused, naming its last line
placement:
  xyz_m: [0.0, 0.0, 0.0]      # the slicer's bed origin in the world
  yaw_rad: 0 deg
