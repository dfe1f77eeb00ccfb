# Real CAD, not made by this project: AutoMate pair 00255, a cap that goes 21.6 mm over a post (an onsertion).
# Source: the AutoMate assets of the isaac-sim/IsaacGymEnvs repository (branch 'automate',
# assets/automate/mesh/00255/asset_{plug,socket}.obj), as one GLB scene in metres with the
# plug in its assembled pose. Its published engagement is in tests/data/realcad/truth.json.
assembly: automate_00255
units: mm
description: "AutoMate plug/socket pair 00255 (real CAD export)"
scene: 00255.glb
parts:
  - {name: socket, category: housing, material: abs}
  - {name: plug, category: block, material: abs}
