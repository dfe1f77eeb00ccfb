# A small spur gearbox: more than one insertion direction.
# The housing (z up, on the table) is open on its +x side. The two shafts are headed and
# enter from the back (+x) through bores in the back wall; bearings and gears go in
# through the side opening (-x), and the side cover closes it, its spigot holding the
# shaft ends. The cover's direction is not declared anywhere: it follows from the spigot.
# The bearings (15.6 mm) stand 0.4 mm apart: 16 mm ones touched rim to rim on the 16 mm
# centres, and in the cell the second one landed on the first.
assembly: gearbox
units: mm
description: Two-shaft spur gearbox with a side cover (8 parts)

parts:
  - name: housing
    category: housing
    material: aluminium
    shape:
      difference:
        - {box: [60, 40, 44]}
        - {box: [57, 32, 36], translate: [2.5, 0, 4]}
      holes:
        - {diameter: 10.02, at: [-30, 0, 14], axis: [1, 0, 0], depth: 5}
        - {diameter: 10.02, at: [-30, 0, 30], axis: [1, 0, 0], depth: 5}

  - name: input_shaft
    category: shaft
    shape:
      union:
        - {cylinder: {diameter: 10.0, height: 61}, rotate: [0, 90, 0]}
        - {cylinder: {diameter: 14.0, height: 3}, rotate: [0, 90, 0], translate: [-3, 0, 0]}
    pose: {translate: [-30, 0, 14]}
  - name: output_shaft
    category: shaft
    shape:
      union:
        - {cylinder: {diameter: 10.0, height: 61}, rotate: [0, 90, 0]}
        - {cylinder: {diameter: 14.0, height: 3}, rotate: [0, 90, 0], translate: [-3, 0, 0]}
    pose: {translate: [-30, 0, 30]}

  - name: input_bearing
    category: bearing
    shape: {stepped_cylinder: [[15.6, 4]], holes: [{diameter: 10.02}], rotate: [0, 90, 0]}
    pose: {translate: [-26, 0, 14]}
  - name: output_bearing
    category: bearing
    shape: {stepped_cylinder: [[15.6, 4]], holes: [{diameter: 10.02}], rotate: [0, 90, 0]}
    pose: {translate: [-26, 0, 30]}

  - name: input_gear
    category: cog
    material: steel
    shape: {stepped_cylinder: [[19, 8]], holes: [{diameter: 10.02}], rotate: [0, 90, 0]}
    pose: {translate: [-22, 0, 14]}
  - name: output_gear
    category: cog
    material: steel
    shape: {stepped_cylinder: [[11.6, 8]], holes: [{diameter: 10.02}], rotate: [0, 90, 0]}
    pose: {translate: [-22, 0, 30]}

  - name: side_cover
    category: cover
    material: aluminium
    shape:
      union:
        - {box: [4, 40, 44], translate: [32, 0, 0]}
        - {box: [3, 31.96, 35.96], translate: [28.5, 0, 4.02]}
      holes:
        - {diameter: 10.02, at: [27, 0, 14], axis: [1, 0, 0], depth: 4}
        - {diameter: 10.02, at: [27, 0, 30], axis: [1, 0, 0], depth: 4}
