"""The paper's models and the store of what they learn from.

The models and policies are math: learning curves (`learning`), the system
model (`system`), the human model (`human`), the cost-benefit decision
(`cost`) and the policies (`policies`), plain functions and values that can
be checked by hand against docs/model.md. The rest persists the attempts they
need: the records of each trial (`records`), the JSON-lines calibration
format (`calibration`) and the SQLite model store (`store`). `performer`
names who acts (the system or the operator), `handoff` what changing it
costs; `checks` holds the input checks every boundary shares.

Nothing here knows about behaviour trees or physics (docs/design.md). What feeds
a decision is plain Python (`exact`: the same bytes on every machine,
docs/determinism.md); only the study's curve families (`families`) use
numpy and scipy.
"""
