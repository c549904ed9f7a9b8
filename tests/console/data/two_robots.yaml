# The console's take-over test: the eye and the crane at work at once, both
# the robots' (the person's priors are far slower); the person takes over one
# of them by its own control, by its agent and node.
mission: console_two_robots
description: The eye looks while the crane braces, for the person to take one over.
agents: [manipulator, crane, eye]
skills:
  eye.acquire: {operator_prior: 60.0}
  crane.brace: {operator_prior: 60.0}
policy: {name: principled}
calibration: ../../../missions/calibration/square.jsonl
tree:
  parallel: ready_first
  success: all
  children:
    - {task: acquire_first, skill: eye.acquire, params: {side: 0, end: first}}
    - {task: brace_first, skill: crane.brace, params: {side: 0, end: first}}
