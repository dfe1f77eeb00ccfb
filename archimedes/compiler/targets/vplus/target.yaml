name: vplus
description: Adept V+ for the Adept Two SCARA (locations, motions, guarded moves, I/O, vision)
extension: v2
comment: ";"
location_name: "{kind}.{part}"
