# Real CAD, not made by this project: AutoMate pair 00437, a flat key in a slot open at both ends; its export is closed only after merging vertices.
# Source: the AutoMate assets of the isaac-sim/IsaacGymEnvs repository (branch 'automate',
# assets/automate/mesh/00437/asset_{plug,socket}.obj), as one GLB scene in metres with the
# plug in its assembled pose. Its published engagement is in tests/data/realcad/truth.json.
assembly: automate_00437
units: mm
description: "AutoMate plug/socket pair 00437 (real CAD export)"
scene: 00437.glb
parts:
  - {name: socket, category: housing, material: abs}
  - {name: plug, category: block, material: abs}
