# Conditions: what the team can observe, tested in the tree. A condition
# succeeds or fails at once (it never runs): `docked` (a latch reports it),
# `braced` (the crane believes it braces the node), `acquired` (the eye holds
# a pose estimate), `at_station` (where the base is), `holding` (what the
# gripper holds). Guards and skips are written with them, and with the
# reactive (`memory: false`) sequence and selector, which start again from
# their first child on every tick.
mission: conditions
description: One side of the square, each step skipped when what it does is done already.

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
    - selector: get_the_beam          # skip the grasp if the gripper holds beam 0
      children:
        - {condition: have_beam, check: holding, params: {side: 0}}
        - {task: grasp, skill: manipulator.grasp, params: {side: 0}}
    - {task: acquire_first, skill: eye.acquire, params: {side: 0, end: first}}
    - {task: brace_first, skill: crane.brace, params: {side: 0, end: first}}
    - sequence: guarded_dock          # reactive: the guard is checked on every tick
      memory: false
      children:
        - {condition: crane_on_node, check: braced, params: {side: 0, end: first}}
        - {task: dock_first, skill: manipulator.dock, params: {side: 0, end: first}}
    - selector: look_unless_seen      # the eye may hold the estimate already
      children:
        - {condition: second_seen, check: acquired, params: {side: 0, end: second}}
        - {task: acquire_second, skill: eye.acquire, params: {side: 0, end: second}}
    - {task: brace_second, skill: crane.brace, params: {side: 0, end: second}}
    - selector: dock_second_unless_done
      memory: false
      children:
        - {condition: second_docked, check: docked, params: {side: 0, end: second}}
        - {task: dock_second, skill: manipulator.dock, params: {side: 0, end: second}}
    - {task: release_beam, skill: manipulator.release, params: {side: 0}}
    - {task: move_on, skill: manipulator.move, params: {side: 0}}
    - {condition: at_side_1, check: at_station, params: {side: 1}}
