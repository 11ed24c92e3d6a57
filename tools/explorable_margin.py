"""A home's explorable area counted with the robot's radius and with the planner's inflation margin.

Coverage's denominator (`l2e.sim.raster.explorable_free`) counts what the sensor sees from where
the robot's body fits (its radius); the planner drives on its own map inflated by the radius plus
`navigation.inflation_margin_m`. A passage between the two widths may count as open for the metric
and be closed for the planner. This prints, per home, the explorable area both ways: a diagnostic
for homes where the planners stop early (docs/results.md, large home 15), not a prediction. The
planner's map is not the raster, and large homes 3 and 14 lose 41 and 26 % by this measure yet are
mapped to 96-98 %.

  .venv/bin/python tools/explorable_margin.py large:15 large:16
"""

from __future__ import annotations

import argparse
import sys

from l2e.evaluation.episode import evaluation_env
from l2e.sim.env import SimConfig
from l2e.sim.raster import explorable_free


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "homes", nargs="+", help="home specs as l2e bench takes them, e.g. large:15"
    )
    args = parser.parse_args(argv)
    print("| home | explorable (robot radius) m2 | with the inflation margin m2 | share |")
    print("|---|---|---|---|")
    for home in args.homes:
        try:
            env = evaluation_env(home, SimConfig())
            env.begin(seed=0)  # the home and its raster; no decision is needed
        except (ValueError, KeyError, FileNotFoundError) as error:
            print(error, file=sys.stderr)
            return 2
        body = env.explorable_m2  # coverage's own denominator (the robot's radius)
        inflated_radius_m = env.config.robot.radius_m + env.config.navigation.inflation_margin_m
        inflated = (
            float(
                explorable_free(env.raster, inflated_radius_m, env.sensor.config.max_range_m).sum()
            )
            * env.config.cell_size_m**2
        )
        print(
            f"| {home} | {body:.1f} | {inflated:.1f} | {inflated / max(body, 1e-9) * 100:.1f} % |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
