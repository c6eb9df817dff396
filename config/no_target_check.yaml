# The navigator without its target checks: done() ends the task at once and navigate() asks
# nothing on arrival, as in the paper.
# For paired comparisons: localnav eval objectnav ... --params config/no_target_check.yaml
navigator:
  ros__parameters:
    check_before_done: false
    check_on_arrival: false
