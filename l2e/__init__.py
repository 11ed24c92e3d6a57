"""l2e: Learning to Explore.

`import l2e` registers the gymnasium env `l2e/Explore-v0` (l2e.sim.env.ExplorationEnv), so
`gym.make("l2e/Explore-v0", home="furnished_home_1", render_mode="rgb_array")` works after it; the
env module itself loads only when an env is made.
"""

import gymnasium

if "l2e/Explore-v0" not in gymnasium.registry:
    gymnasium.register(id="l2e/Explore-v0", entry_point="l2e.sim.env:ExplorationEnv")
