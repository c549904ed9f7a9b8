# Decorators: one child each, its result changed or its running bounded.
#   retry          runs its child again after a failure, `attempts` runs in all
#   timeout        stops its child after `seconds` of simulated time: a failure
#   invert         success <-> failure
#   force_success  a failure counts as success (a best-effort step)
#   force_failure  a success counts as failure
#   once           its child runs to completion once; later it gives that result
mission: decorators
description: One side of the square with every decorator in a place it makes sense.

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
    - retry: first_end                # the first end, twice at most ...
      attempts: 2
      child:
        sequence: steps
        children:
          - once: grasp_once          # ... but the beam is grasped only once
            child: {task: grasp, skill: manipulator.grasp, params: {side: 0}}
          - {task: acquire_first, skill: eye.acquire, params: {side: 0, end: first}}
          - {task: brace_first, skill: crane.brace, params: {side: 0, end: first}}
          - {task: dock_first, skill: manipulator.dock, params: {side: 0, end: first}}
    - selector: look_at_second        # the robot's own look, bounded in time,
      children:                       # else the operator's
        - timeout: quick_look
          seconds: 60
          child:
            task: acquire_second
            skill: eye.acquire
            params: {side: 0, end: second}
            mode: autonomous
            attempts: 5
        - task: acquire_second_by_hand
          skill: eye.acquire
          params: {side: 0, end: second}
          mode: operator
    - {task: brace_second, skill: crane.brace, params: {side: 0, end: second}}
    - invert: not_docked_yet          # a guard: the second end is not docked
      child: {condition: second_docked, check: docked, params: {side: 0, end: second}}
    - {task: dock_second, skill: manipulator.dock, params: {side: 0, end: second}}
    - {task: release_beam, skill: manipulator.release, params: {side: 0}}
    - selector: look_back_then_move   # force_failure: do it, then go on to the next
      children:
        - force_failure: look_back
          child:
            force_success: best_effort_look   # whatever the eye sees
            child: {task: look_back, skill: eye.acquire, params: {side: 0, end: first}}
        - {task: move_on, skill: manipulator.move, params: {side: 0}}
