# Real CAD, not made by this project: AutoMate pair 00077, a ring that goes over a boss (an onsertion), 0.86 mm of clearance per side.
# Source: the AutoMate assets of the isaac-sim/IsaacGymEnvs repository (branch 'automate',
# assets/automate/mesh/00077/asset_{plug,socket}.obj), as one GLB scene in metres with the
# plug in its assembled pose. Its published engagement is in tests/data/realcad/truth.json.
assembly: automate_00077
units: mm
description: "AutoMate plug/socket pair 00077 (real CAD export)"
scene: 00077.glb
parts:
  - {name: socket, category: housing, material: abs}
  - {name: plug, category: block, material: abs}
