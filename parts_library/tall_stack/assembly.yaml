# A tall, unstable intermediate stack: six narrow spacers on a rod in a base disk.
# Stacked before the rod is in, the spacers make a column 48 mm high and 8 mm wide that
# topples; with the rod first, each spacer is guided and the stack stands.
assembly: tall_stack
units: mm
description: Spacer column on a rod (9 parts)

parts:
  - name: base
    category: disk
    material: steel
    shape: {stepped_cylinder: [[40, 4]], holes: [{diameter: 3.02}]}
  - name: rod
    category: pin
    shape: {stepped_cylinder: [[3.0, 52]]}
  - {name: spacer_1, category: spacer, shape: {stepped_cylinder: [[8, 8]], holes: [{diameter: 3.05}]}, pose: {translate: [0, 0, 4]}}
  - {name: spacer_2, category: spacer, shape: {stepped_cylinder: [[8, 8]], holes: [{diameter: 3.05}]}, pose: {translate: [0, 0, 12]}}
  - {name: spacer_3, category: spacer, shape: {stepped_cylinder: [[8, 8]], holes: [{diameter: 3.05}]}, pose: {translate: [0, 0, 20]}}
  - {name: spacer_4, category: spacer, shape: {stepped_cylinder: [[8, 8]], holes: [{diameter: 3.05}]}, pose: {translate: [0, 0, 28]}}
  - {name: spacer_5, category: spacer, shape: {stepped_cylinder: [[8, 8]], holes: [{diameter: 3.05}]}, pose: {translate: [0, 0, 36]}}
  - {name: spacer_6, category: spacer, shape: {stepped_cylinder: [[8, 8]], holes: [{diameter: 3.05}]}, pose: {translate: [0, 0, 44]}}
  - name: cap
    category: collar
    shape: {stepped_cylinder: [[10, 2]]}
    pose: {translate: [0, 0, 52]}
