name: pert
description: production planning - schedule, critical path, slack and when each part is needed
extension: csv
