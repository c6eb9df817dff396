# The navigator without its target check: done() ends the task at once, as in the paper.
# For paired comparisons: localnav eval objectnav ... --params config/no_target_check.yaml
navigator:
  ros__parameters:
    check_before_done: false
