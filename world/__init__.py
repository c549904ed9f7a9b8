"""The Pymunk world of the square assembly (DESIGN.md): scene, agents,
actions, faults, simulated operators and the simulated clock."""
