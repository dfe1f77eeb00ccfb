# Toppling: when does a free-standing column of parts fall over?
#   method: ratio  the paper's rule: height over footprint diameter above ratio_threshold
#   method: com    the centre of mass against the support footprint: the tilt needed to
#                  topple it must be at least min_tip_angle_deg (robot and table shake)
toppling:
  method: ratio
  ratio_threshold: 1.5
  min_tip_angle_deg: 15.0
