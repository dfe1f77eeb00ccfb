# Real CAD, not made by this project: the Factory round 8 mm peg, tight (7.995 mm peg in an 8.1 mm hole).
# Source: the Factory assets of the isaac-sim/IsaacGymEnvs repository (branch 'main',
# assets/factory/mesh/factory_insertion/), in metres, each part in its own frame with its
# base at z = 0. factory_asset_info_insertion.yaml there gives the sizes: the hole block is
# 8.992 mm tall and its hole 8.9916 mm deep, so the seated peg's base is 0.0004 mm up.
# trimesh calls the hole blocks open: their caps meet the subdivided walls at T-junctions.
assembly: factory_round
units: mm
description: "Factory round 8 mm peg in its hole, tight fit (real CAD export)"
parts:
  - name: hole_block
    mesh: {file: round_hole_8mm_subdiv_3x.obj, units: m}
    category: housing
    material: steel
  - name: peg
    mesh: {file: round_peg_8mm_tight.obj, units: m}
    category: pin
    material: steel
    pose: {translate: [0, 0, 0.0004]}
