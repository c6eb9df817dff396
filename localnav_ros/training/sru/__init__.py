"""Training the SRU planner in the simulator: rollouts, the privileged expert, DAgger, the recipe.

Simulator-only: the planner on the robot imports none of this (`localnav train sru` runs it).
"""

__all__ = ["dagger", "expert", "rollout", "train"]
