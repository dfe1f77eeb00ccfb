# End effectors of the workcell (paper section II): what each can pick.
tools:
  gripper:                    # two-finger pneumatic gripper
    min_width_mm: 0.8
    max_width_mm: 25.0
    payload_g: 500.0
  vacuum:                     # vacuum gripper: needs a flat face on top
    min_flat_area_mm2: 12.0
    payload_g: 200.0
