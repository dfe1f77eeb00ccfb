name: sim
description: the program the pybullet workcell executes (the modern counterpart of IGRIP GSL)
extension: sim
comment: "#"
location_name: "{kind}_{part}"
name_limit: 32
