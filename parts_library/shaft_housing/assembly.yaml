# A shaft through a housing: the gear stands in a round-bottomed slot, the shaft goes
# along x through both end walls and the gear's bore (its far end 1 mm out of the
# housing), and a collar goes on its near end. Nothing here says which way a part goes
# in: the gear drops in from above, and the shaft can only travel along x. A SCARA
# moves parts straight down, so the planner turns the work for the shaft.
assembly: shaft_housing
units: mm
description: Shaft through a housing and its gear, a collar on its end (4 parts)

parts:
  - name: housing
    category: housing
    material: aluminium
    shape:
      difference:
        - {box: [40, 30, 34]}
        - {box: [8.2, 26.1, 20], translate: [0, 0, 17]}
        - {cylinder: {diameter: 26.1, height: 8.2}, rotate: [0, 90, 0], translate: [-4.1, 0, 17]}
      holes:
        - {diameter: 8.04, at: [-20, 0, 17], axis: [1, 0, 0], depth: 40}

  - name: gear
    category: cog
    material: steel
    shape: {stepped_cylinder: [[26, 8]], holes: [{diameter: 8.04}], rotate: [0, 90, 0]}
    pose: {translate: [-4, 0, 17]}

  - name: shaft
    category: shaft
    shape: {cylinder: {diameter: 8.0, height: 45}, rotate: [0, 90, 0]}
    pose: {translate: [-21, 0, 17]}

  - name: collar_a
    category: collar
    shape: {stepped_cylinder: [[14, 4]], holes: [{diameter: 8.04}], rotate: [0, 90, 0]}
    pose: {translate: [20, 0, 17]}
