"""Mission: the scenario loaded from a mission file (and, with the episode, the task blackboard)."""
