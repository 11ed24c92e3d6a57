"""The simulated world: homes, pymunk physics, robot, range sensor and the gymnasium env."""

import gymnasium

if "l2e/Explore-v0" not in gymnasium.registry:
    gymnasium.register(id="l2e/Explore-v0", entry_point="l2e.sim.env:ExplorationEnv")
