# Materials: density in g/cm^3 and a coefficient of friction against steel.
# Masses and centres of mass use the density; the simulation uses the friction.
materials:
  steel:     {density: 7.85, friction: 0.5}
  stainless: {density: 8.00, friction: 0.5}
  brass:     {density: 8.50, friction: 0.4}
  aluminium: {density: 2.70, friction: 0.6}
  bronze:    {density: 8.80, friction: 0.35}
  nylon:     {density: 1.15, friction: 0.3}
  abs:       {density: 1.05, friction: 0.4}
