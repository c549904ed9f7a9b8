# A variant of the square that shows the format is general: while the eye
# repositions to the beam's second end, the crane re-braces at the same
# time (steps 5 and 6 run in a `parallel`). Both branches may ask for the one
# operator at once; the second request waits in the queue, and the log
# records the wait (`request` events).
mission: square_parallel
description: The square with steps 5 and 6 in parallel, sharing one operator.

agents: [manipulator, crane, eye]

# The square's skills, keyed and priced as missions/square.yaml says why.
skills:
  manipulator.grasp: {mode: operator}
  manipulator.dock: {operator_prior: 60.0, context: [end]}
  eye.acquire: {operator_prior: 20.0}
  crane.brace: {operator_prior: 40.0, context: [end]}
  manipulator.release: {operator_prior: 8.0}
  manipulator.move: {operator_prior: 45.0}

policy:
  name: principled
  take_back: 2.5
  prices: {operator: 1.0, teleoperated: 0.0, autonomous: 1.0, repair: 0.0, failure: 900.0}

# The same agents doing the same skills: the square's calibration serves.
calibration: calibration/square.jsonl

subtrees:
  first_end:
    params: {side: int}
    tree:
      sequence: first_end
      children:
        - {task: grasp, skill: manipulator.grasp, params: {side: $side}}
        - {task: acquire_first, skill: eye.acquire, params: {side: $side, end: first}}
        - selector: first_node      # unless the crane braces it already (the last side's)
          children:
            - {condition: braced_already, check: braced, params: {side: $side, end: first}}
            - {task: brace_first, skill: crane.brace, params: {side: $side, end: first}}
        - {task: dock_first, skill: manipulator.dock, params: {side: $side, end: first}}

  second_end:
    params: {side: int}
    tree:
      sequence: second_end
      children:
        - parallel: look_and_brace      # succeeds when both branches have
          success: all
          children:
            - {task: acquire_second, skill: eye.acquire, params: {side: $side, end: second}}
            - {task: brace_second, skill: crane.brace, params: {side: $side, end: second}}
        - {task: dock_second, skill: manipulator.dock, params: {side: $side, end: second}}
        - {task: release_beam, skill: manipulator.release, params: {side: $side}}
        - {task: move_on, skill: manipulator.move, params: {side: $side}}

tree:
  repeat: square
  count: 4
  var: k
  child:
    sequence: side
    children:
      - subtree: first_end
        args: {side: $k}
      - subtree: second_end
        args: {side: $k}
