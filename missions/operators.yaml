# Simulated operator profiles (world/operators.py). Per skill, a ground-truth
# learning curve from one of three families, so the paper's log predictor is
# tested against curves it does not share:
#   log:          t(k) = max(floor, a*ln(k) + b)
#   power:        t(k) = asymptote + (first - asymptote) * k**(-rate)
#   exponential:  t(k) = asymptote + (first - asymptote) * exp(-rate*(k-1))
# k = 1, 2, ... is the operator's trial of that skill. Times in seconds.
# noise: lognormal sd of trial-to-trial noise (mean 1); failure_rate: chance of
# a slip per attempt (a gross placement error the physics turns into a
# failure); drop_rate: chance a teleoperated dock drops the beam under the
# press (the system's rate, from calibration, is about 0.02 per dock attempt:
# a novice's grip is as unsure, an expert's four times surer); precision: placement sd (m) when teleoperating; hand_mass: the
# arm's effective mass under teleoperation (kg); notice_delay: seconds a
# watching operator takes to notice a stuck crane (null: never);
# takeover_rate: human-initiated takeovers per minute of watching;
# switch_in_time: seconds to take over an agent the system had (find one's
# bearings in its camera views, take the hand controller, confirm the mode
# change): practice shortens it (world/README.md, "Hand-offs").
# fatigue (optional; leave out: never tires): times are multiplied by
# 1 + alpha*W, W the share of the recent past spent teleoperating,
# exponentially discounted over time_constant seconds (rest recovers).

novice:
  description: first time at the controls; learns fast, slow to notice faults
  noise: 0.25
  failure_rate: 0.04
  drop_rate: 0.02
  precision: 0.004
  hand_mass: 6.0
  notice_delay: 20.0
  takeover_rate: 0.0
  switch_in_time: 8.0
  skills:
    manipulator:
      grasp: {curve: {family: log, a: -8.0, b: 40.0, floor: 12.0}}
      dock: {curve: {family: log, a: -24.0, b: 95.0, floor: 28.0}}
      release: {curve: {family: power, first: 10.0, asymptote: 4.0, rate: 0.6}}
      move: {curve: {family: log, a: -9.0, b: 45.0, floor: 18.0}}
    eye:
      acquire: {curve: {family: power, first: 40.0, asymptote: 12.0, rate: 0.5}}
    crane:
      brace: {curve: {family: exponential, first: 45.0, asymptote: 16.0, rate: 0.2}}
      release: {curve: {family: power, first: 10.0, asymptote: 4.0, rate: 0.5}}

intermediate:
  description: some hours of practice; power-law learner
  noise: 0.2
  failure_rate: 0.03
  drop_rate: 0.01
  precision: 0.003
  hand_mass: 5.0
  notice_delay: 8.0
  takeover_rate: 0.05
  switch_in_time: 5.0
  skills:
    manipulator:
      grasp: {curve: {family: power, first: 25.0, asymptote: 10.0, rate: 0.5}}
      dock: {curve: {family: power, first: 50.0, asymptote: 20.0, rate: 0.45}}
      release: {curve: {family: power, first: 7.0, asymptote: 3.5, rate: 0.5}}
      move: {curve: {family: exponential, first: 30.0, asymptote: 15.0, rate: 0.25}}
    eye:
      acquire: {curve: {family: log, a: -6.0, b: 24.0, floor: 9.0}}
    crane:
      brace: {curve: {family: power, first: 28.0, asymptote: 13.0, rate: 0.5}}
      release: {curve: {family: power, first: 7.0, asymptote: 3.5, rate: 0.5}}

expert:
  description: trained operator near the plateau; exponential learner
  noise: 0.12
  failure_rate: 0.01
  drop_rate: 0.005
  precision: 0.002
  hand_mass: 5.0
  notice_delay: 3.0
  takeover_rate: 0.1
  switch_in_time: 3.0
  skills:
    manipulator:
      grasp: {curve: {family: exponential, first: 14.0, asymptote: 8.0, rate: 0.3}}
      dock: {curve: {family: exponential, first: 26.0, asymptote: 14.0, rate: 0.3}}
      release: {curve: {family: exponential, first: 5.0, asymptote: 3.0, rate: 0.3}}
      move: {curve: {family: exponential, first: 18.0, asymptote: 11.0, rate: 0.3}}
    eye:
      acquire: {curve: {family: exponential, first: 12.0, asymptote: 6.0, rate: 0.3}}
    crane:
      brace: {curve: {family: exponential, first: 16.0, asymptote: 10.0, rate: 0.3}}
      release: {curve: {family: exponential, first: 5.0, asymptote: 3.0, rate: 0.3}}

noisy:
  description: erratic; large trial-to-trial noise, slips, misses faults, grabs control
  noise: 0.5
  failure_rate: 0.08
  drop_rate: 0.03
  precision: 0.005
  hand_mass: 7.0
  notice_delay: 30.0
  takeover_rate: 0.5
  switch_in_time: 8.0
  skills:
    manipulator:
      grasp: {curve: {family: log, a: -6.0, b: 35.0, floor: 12.0}}
      dock: {curve: {family: log, a: -18.0, b: 80.0, floor: 25.0}}
      release: {curve: {family: log, a: -2.0, b: 9.0, floor: 4.0}}
      move: {curve: {family: power, first: 40.0, asymptote: 18.0, rate: 0.4}}
    eye:
      acquire: {curve: {family: log, a: -8.0, b: 35.0, floor: 10.0}}
    crane:
      brace: {curve: {family: log, a: -10.0, b: 42.0, floor: 15.0}}
      release: {curve: {family: log, a: -2.0, b: 9.0, floor: 4.0}}

tired:
  description: "an expert's skills, but tires: ten minutes at the controls without a break nearly doubles their times"
  noise: 0.12
  failure_rate: 0.01
  precision: 0.002
  hand_mass: 5.0
  notice_delay: 3.0
  takeover_rate: 0.1
  switch_in_time: 3.0
  fatigue: {alpha: 1.0, time_constant: 300.0}
  skills:
    manipulator:
      grasp: {curve: {family: exponential, first: 14.0, asymptote: 8.0, rate: 0.3}}
      dock: {curve: {family: exponential, first: 26.0, asymptote: 14.0, rate: 0.3}}
      release: {curve: {family: exponential, first: 5.0, asymptote: 3.0, rate: 0.3}}
      move: {curve: {family: exponential, first: 18.0, asymptote: 11.0, rate: 0.3}}
    eye:
      acquire: {curve: {family: exponential, first: 12.0, asymptote: 6.0, rate: 0.3}}
    crane:
      brace: {curve: {family: exponential, first: 16.0, asymptote: 10.0, rate: 0.3}}
      release: {curve: {family: exponential, first: 5.0, asymptote: 3.0, rate: 0.3}}
