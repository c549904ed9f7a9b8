# The console's browser test: the pre-scripted grasp is offered to the person,
# the eye's acquisition goes to the robot (its expected 11 s beat the person's
# prior of 11.5 s), and a person who takes it over and then idles is taken
# back after c*N = 1.001 x 11.5 s of their time.
mission: console_take_back
description: A grasp for the person, an acquisition for the robot to lose and win back.
agents: [manipulator, crane, eye]
skills:
  manipulator.grasp: {mode: operator}
  eye.acquire: {operator_prior: 11.5}
policy:
  name: full                # the policy with a take-back (c below)
  take_back: 1.001
calibration: ../../../missions/calibration/square.jsonl
tree:
  sequence: side_0
  children:
    - {task: grasp, skill: manipulator.grasp, params: {side: 0}}
    - {task: acquire_first, skill: eye.acquire, params: {side: 0, end: first}}
