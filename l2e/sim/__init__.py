"""The simulated world: homes, pymunk physics, robot, range sensor and the gymnasium env
(registered as `l2e/Explore-v0` by `import l2e`)."""
