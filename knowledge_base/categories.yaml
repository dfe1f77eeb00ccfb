# Part categories: the words the rules use for parts, each with its default material.
# When an assembly does not name a part's category, archimedes infers it from the
# geometry with the thresholds under `inference` (lengths in mm), and says so.
# `vision: true`: the compiler has the camera locate a part of this category before it is
# picked (parts that stand loose on the tray); the others wait in kit holes or feeders.
categories:
  pin:      {material: steel,  description: slender round part slid or pressed into holes}
  shaft:    {material: steel,  description: slender round part that carries other parts}
  disk:     {material: brass, vision: true,  description: flat round part, often with holes}
  cog:      {material: brass, vision: true,  description: toothed wheel (modelled as stepped cylinders)}
  washer:   {material: steel,  description: thin flat ring}
  spacer:   {material: brass,  description: round tube that sets a distance}
  collar:   {material: steel,  description: short round part with a bore}
  bearing:  {material: steel,  description: ring that supports a shaft}
  housing:  {material: aluminium, vision: true, description: hollow part that encloses others}
  cover:    {material: aluminium, vision: true, description: plate that closes a housing}
  plate:    {material: aluminium, vision: true, description: flat part, not round}
  block:    {material: aluminium, description: compact part that fits no other category}
  link:     {material: steel,  description: closed ring of a chain}

inference:
  round_tolerance: 0.03      # two principal inertias within 3 % -> the part is round
  slender_ratio: 2.0         # height / diameter at or above which a round part is a pin or shaft
  pin_max_diameter: 8.0      # a slender round part up to this diameter is a pin (dowels)
  flat_ratio: 0.35           # height / diameter at or below which a round part is a disk
  washer_ratio: 0.15         # ... and at or below this, with a bore, a washer
  bore_fraction: 0.9         # solid fraction of the enclosing cylinder below which it has a bore
  tube_fraction: 0.6         # a round part below this solid fraction is a spacer
  plate_ratio: 0.15          # thinnest / largest extent at or below which a part is a plate
  hollow_fraction: 0.5       # a part filling less of its box than this is a housing
