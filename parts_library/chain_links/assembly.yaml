# Truly interlocked: two linked chain links. No translation separates them, and no
# subassembly split helps; only a non-translational motion threads one through the
# other. A planner must say so, naming both parts.
assembly: chain_links
units: mm
description: Two linked rectangular chain links (interlocked)

parts:
  - name: link_1
    category: link
    shape:
      difference:
        - {box: [20, 4, 12], translate: [0, 0, -6]}
        - {box: [14, 6, 6], translate: [0, 0, -3]}
  - name: link_2
    category: link
    shape:
      difference:
        - {box: [20, 12, 4], translate: [14, 0, -2]}
        - {box: [14, 6, 6], translate: [14, 0, -3]}
