# An assembly built from files: every part is a mesh or a drawing, in four formats.
# Two pegs stand in the base plate; spacer tubes slide over them and the top plate,
# a 2 3/4-D DXF profile (outline and two holes, 4 mm thick), caps the stack.
# The files are made by ../make_mesh_files.py.
assembly: bracket
units: mm
description: Peg-and-spacer bracket from STL, OBJ, PLY, 3MF and DXF files (6 parts)

parts:
  - name: base_plate
    mesh: base_plate.stl
    material: aluminium
  - name: peg_left
    mesh: peg.obj
    pose: {translate: [-20, 0, 0]}
  - name: peg_right
    mesh: {file: peg.ply, units: mm}
    pose: {translate: [20, 0, 0]}
  - name: spacer_left
    mesh: spacer.3mf
    category: spacer
    pose: {translate: [-20, 0, 5]}
  - name: spacer_right
    mesh: spacer.3mf
    category: spacer
    pose: {translate: [20, 0, 5]}
  - name: top_plate
    dxf: {file: top_plate.dxf}
    material: aluminium
    pose: {translate: [0, 0, 15]}
