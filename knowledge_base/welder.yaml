# The laser spot-beam welder, held in the manipulator.
welder:
  cone_half_angle_deg: 30.0   # the beam may come from up to this far off the weld's approach
  cone_rays: 12               # directions sampled on each ring of the cone (two rings)
  max_tilt_deg: 60.0          # the arm holds the welder no further than this from vertical
  reach_mm: 60.0              # focal distance: the head stands this far from the spot
