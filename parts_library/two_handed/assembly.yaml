# No one-part-at-a-time sequence, but a plan from two subassemblies.
# Two C-channels nest along x. Each carries a pin in a blind hole, and each pin is
# capped by the other channel's flange, so every single part is locked by the rest.
# Channel A with its pin slides out along -x from channel B with its pin, and each pin
# lifts out of its own channel (A's through an access hole in its top flange): build
# the halves apart, then join them.
assembly: two_handed
units: mm
description: Nested channels with captive pins (4 parts, needs two subassemblies)

parts:
  - name: channel_a
    category: block
    material: aluminium
    shape:
      union:
        - {box: [2, 20, 16], translate: [-11, 0, -8]}
        - {box: [16, 20, 2], translate: [-4, 0, 6]}
        - {box: [16, 20, 2], translate: [-4, 0, -8]}
      holes:
        - {diameter: 3.02, at: [-2, 0, -6], axis: [0, 0, -1], depth: 1}
        # an access hole in the top flange, for putting pin_a in
        - {diameter: 3.5, at: [-2, 0, 8], axis: [0, 0, -1], depth: 2}
  - name: pin_a
    category: pin
    shape: {stepped_cylinder: [[3.0, 3.0]]}
    pose: {translate: [-2, 0, -7]}
  - name: channel_b
    category: block
    material: aluminium
    shape:
      union:
        - {box: [2, 20, 8], translate: [11, 0, -4]}
        - {box: [16, 20, 2], translate: [4, 0, 2]}
        - {box: [16, 20, 2], translate: [4, 0, -4]}
      holes:
        - {diameter: 3.02, at: [2, 0, 4], axis: [0, 0, -1], depth: 1}
  - name: pin_b
    category: pin
    shape: {stepped_cylinder: [[3.0, 3.0]]}
    pose: {translate: [2, 0, 3]}
