# The console's stuck-crane test: the robot's brace sticks (every one
# does here), and the person's dock after it begins by freeing the crane
# and bracing the node by hand: the page shows that mending, counting its
# seconds down, and the controls move nothing until it is done.
mission: console_stuck_crane
description: A brace that sticks, then the person's dock.
agents: [manipulator, crane, eye]
skills:
  manipulator.grasp: {mode: operator}
  eye.acquire: {mode: autonomous}
  crane.brace: {mode: autonomous}
  manipulator.dock: {mode: operator}
world:
  crane: {stuck_probability: 1.0}
calibration: ../../../missions/calibration/square.jsonl
tree:
  sequence: side_0
  children:
    - {task: grasp, skill: manipulator.grasp, params: {side: 0}}
    - {task: acquire_first, skill: eye.acquire, params: {side: 0, end: first}}
    - {task: brace_first, skill: crane.brace, params: {side: 0, end: first}}
    - {task: dock_first, skill: manipulator.dock, params: {side: 0, end: first}}
