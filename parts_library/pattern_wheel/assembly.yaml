# The pattern wheel: a 13-part subassembly of the Sandia dual stronglink (the paper's
# Figure 1), modelled as stepped cylinders with holes. Clockwork dimensions in mm.
#
# Two disks form a welded subassembly; their four pin holes must stay aligned until the
# pins pass through both or the disks are welded. The pins protrude 0.8 mm below the
# base disk (they locate the wheel in the stronglink frame), so they cannot be inserted
# while the base disk rests on the table. Four pinion cogs are onserted on the pin tops,
# and the pattern wheel proper rides on the arbor's collar, covering the weld spots.
#
# Fits: pins 1.50 in 1.52 holes, arbor 4.00 in 4.02 bores (0.01 mm radial clearance).
assembly: pattern_wheel
units: mm
description: Pattern wheel of the Sandia dual stronglink (13 parts)

parts:
  - name: base_disk
    category: disk
    material: stainless
    shape:
      stepped_cylinder: [[30.0, 1.2]]
      holes:
        - {diameter: 4.02}
        - {diameter: 1.52, polar: {count: 4, radius: 9.0}}

  - name: top_disk
    category: disk
    material: stainless
    shape:
      stepped_cylinder: [[22.0, 1.2]]
      holes:
        - {diameter: 4.02}
        - {diameter: 1.52, polar: {count: 4, radius: 9.0}}
    pose: {translate: [0, 0, 1.2]}

  - name: pin_1
    category: pin
    shape: {stepped_cylinder: [[1.5, 4.4]]}
    pose: {translate: [9.0, 0, -0.8]}
  - name: pin_2
    category: pin
    shape: {stepped_cylinder: [[1.5, 4.4]]}
    pose: {translate: [0, 9.0, -0.8]}
  - name: pin_3
    category: pin
    shape: {stepped_cylinder: [[1.5, 4.4]]}
    pose: {translate: [-9.0, 0, -0.8]}
  - name: pin_4
    category: pin
    shape: {stepped_cylinder: [[1.5, 4.4]]}
    pose: {translate: [0, -9.0, -0.8]}

  # pinion cogs: a 6 mm toothed rim on a 3 mm hub, onserted on the pin tops
  - name: cog_1
    category: cog
    material: brass
    shape: {stepped_cylinder: [[6.0, 0.8], [3.0, 0.4]], holes: [{diameter: 1.52}]}
    pose: {translate: [9.0, 0, 2.4]}
  - name: cog_2
    category: cog
    material: brass
    shape: {stepped_cylinder: [[6.0, 0.8], [3.0, 0.4]], holes: [{diameter: 1.52}]}
    pose: {translate: [0, 9.0, 2.4]}
  - name: cog_3
    category: cog
    material: brass
    shape: {stepped_cylinder: [[6.0, 0.8], [3.0, 0.4]], holes: [{diameter: 1.52}]}
    pose: {translate: [-9.0, 0, 2.4]}
  - name: cog_4
    category: cog
    material: brass
    shape: {stepped_cylinder: [[6.0, 0.8], [3.0, 0.4]], holes: [{diameter: 1.52}]}
    pose: {translate: [0, -9.0, 2.4]}

  # arbor: shank through both disks, a collar standing on the top disk
  - name: arbor
    category: shaft
    material: steel
    shape:
      union:
        - {stepped_cylinder: [[4.0, 6.6]]}
        - {stepped_cylinder: [[7.0, 1.6]], translate: [0, 0, 2.4]}
    pose: {translate: [0, 0, 0]}

  - name: wheel
    category: cog
    material: brass
    shape:
      stepped_cylinder: [[28.0, 1.0]]
      holes:
        - {diameter: 4.02}
        - {diameter: 2.0, polar: {count: 6, radius: 7.0, start_deg: 30}}
    pose: {translate: [0, 0, 4.0]}

  - name: washer
    category: washer
    material: steel
    shape: {stepped_cylinder: [[7.0, 0.5]], holes: [{diameter: 4.02}]}
    pose: {translate: [0, 0, 5.0]}

subassemblies:
  - {name: disk_pair, parts: [base_disk, top_disk]}

welds:
  # four laser spot welds in the corner where the top disk's rim meets the base disk,
  # between the pins; the beam comes from above
  - name: disk_weld
    parts: [base_disk, top_disk]
    points: [[7.7782, 7.7782, 1.2], [-7.7782, 7.7782, 1.2], [-7.7782, -7.7782, 1.2], [7.7782, -7.7782, 1.2]]
    approach: [0, 0, 1]
