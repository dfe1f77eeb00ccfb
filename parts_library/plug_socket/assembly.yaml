# A multi-body glTF scene used as an assembly: a square plug in its socket. The bodies
# and their placement come from the file (in metres); only the labels are added here.
assembly: plug_socket
units: mm
description: Square plug in a blind socket, from a GLB scene
scene: plug_socket.glb
parts:
  - {name: socket, category: housing, material: abs}
  - {name: plug, category: block, material: abs}
