# The console's slow-hand test: the move is offered to the
# person (the `operator` policy asks them first), who does not answer in
# time: with `--answer-within` it is declined for them and the robot moves.
mission: console_slow_hand
description: One move offered to a person who leaves it unanswered.
agents: [manipulator, crane, eye]
policy: {name: operator}
calibration: ../../../missions/calibration/square.jsonl
tree:
  sequence: take
  children:
    - {task: move_on, skill: manipulator.move, params: {side: 0}}
