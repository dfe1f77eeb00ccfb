# Real CAD, not made by this project: AutoMate pair 00014, a U-shaped handle whose two legs go into slots; the mating faces overlap by tessellation (0.13 mm^3).
# Source: the AutoMate assets of the isaac-sim/IsaacGymEnvs repository (branch 'automate',
# assets/automate/mesh/00014/asset_{plug,socket}.obj), as one GLB scene in metres with the
# plug in its assembled pose. Its published engagement is in tests/data/realcad/truth.json.
assembly: automate_00014
units: mm
description: "AutoMate plug/socket pair 00014 (real CAD export)"
scene: 00014.glb
parts:
  - {name: socket, category: housing, material: abs}
  - {name: plug, category: block, material: abs}
