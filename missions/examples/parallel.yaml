# Parallels: children run at once, each agent in one branch only (an agent
# does one thing at a time; `validate` says so when two branches share one).
# `success: all` (the default), `one` (the first success ends it), or a
# number N: the parallel succeeds when N children have, and fails when so
# many have failed that N cannot be reached; the children still running are
# stopped when it ends. With `all` and `one`, any child's failure fails it.
mission: parallel
description: One side of the square; the eye looks while the crane braces.

agents: [manipulator, crane, eye]

skills:
  manipulator.grasp: {mode: operator}
  manipulator.dock: {operator_prior: 60.0, context: [end]}
  eye.acquire: {operator_prior: 20.0}
  crane.brace: {operator_prior: 40.0}
  manipulator.release: {operator_prior: 8.0}
  manipulator.move: {operator_prior: 45.0}

calibration: ../calibration/square.jsonl

tree:
  sequence: side_0
  children:
    - {task: grasp, skill: manipulator.grasp, params: {side: 0}}
    - parallel: ready_first           # both must succeed
      success: all
      children:
        - {task: acquire_first, skill: eye.acquire, params: {side: 0, end: first}}
        - {task: brace_first, skill: crane.brace, params: {side: 0, end: first}}
    - {task: dock_first, skill: manipulator.dock, params: {side: 0, end: first}}
    - parallel: ready_second          # two of the two: N of M with N = M
      success: 2
      children:
        - {task: acquire_second, skill: eye.acquire, params: {side: 0, end: second}}
        - {task: brace_second, skill: crane.brace, params: {side: 0, end: second}}
    - {task: dock_second, skill: manipulator.dock, params: {side: 0, end: second}}
    - {task: release_beam, skill: manipulator.release, params: {side: 0}}
    - {task: move_on, skill: manipulator.move, params: {side: 0}}
