# Named closed-loop scenarios for `localnav run SCENARIO` and `localnav record SCENARIO`.
# A scenario is a generated home (seed + the goals it must contain), a start room and a
# sequence of goals; goal texts follow localnav_ros.sim.episodes.goal_for_text.
handheld_four_targets:
  description: the paper's handheld run, four sequential targets starting in the bathroom
  platform: handheld
  home_seed: 7
  n_rooms: 7
  start_room: bathroom
  goals: [sofa, piano, bathtub, person sitting at a table]
quadruped_person_chair:
  description: the paper's quadruped run, an open-vocabulary goal found by exploring and looking around
  platform: quadruped
  home_seed: 11
  n_rooms: 5
  start_room: kitchen
  goals: [chair with a person sitting on it]
