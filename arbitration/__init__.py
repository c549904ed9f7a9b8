"""The paper's models, as pure math: learning curves, the system model, the
human model, the cost-benefit decision, policies, and the model store.

Nothing here knows about behaviour trees or physics (DESIGN.md), so every
function can be checked by hand against MODEL.md.
"""
