# Which rules run. Disable a rule by its name (archimedes rules lists them), e.g.
#   disabled_rules: [toppling_ratio]
# A --config FILE given on the command line is read instead of this one.
disabled_rules: []
