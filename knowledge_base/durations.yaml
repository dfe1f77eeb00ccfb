# Nominal operator durations in seconds (for plan cost and the PERT target).
durations:
  place: 6.0
  insert: 9.0
  onsert: 8.0
  multi-insert: 5.0          # per part after the first
  multi-onsert: 5.0          # per part after the first
  weld: 12.0                 # per spot
  tool_change: 7.0
  invert: 15.0
  reorient: 15.0             # the flipper turns the partial assembly between two steps
