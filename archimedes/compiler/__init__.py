"""Stage 5 (in progress): the retargetable compiler. So far its computational cores:
the workcell and SCARA kinematics, the precomputed vision fit and the PERT schedule."""
