# The prompt with every section that stays the same within an episode first (role, objective,
# actions, response format, rules), then the rooms, then what changes at every decision (current
# state, history, images), so llama.cpp keeps more of its KV cache from one decision to the next
# (localnav_ros/prompting/text.py SectionOrder). Layer it over the defaults:
#   localnav eval objectnav --params config/prompt_cache_friendly.yaml ...
# The shipped adapter was trained on the paper's order (the default); see docs/journal.md for
# what this order does to it.
prompt_composer:
  ros__parameters:
    section_order: cache_friendly
