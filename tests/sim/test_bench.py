import json
from dataclasses import replace

from l2e.benchmark import markdown_table, run_bench, write_outputs
from l2e.cli import main
from l2e.explore.state import StateConfig
from l2e.sim.env import SimConfig


def test_bench_writes_every_episode_a_table_and_plots(tmp_path):
    config = replace(SimConfig(time_budget_s=20.0), state=StateConfig(image_size_px=32))
    results = run_bench(["empty_home_1"], ["nf", "rs"], [0, 1], config, workers=1, progress=False)
    assert [(r.planner, r.seed) for r in results] == [("nf", 0), ("nf", 1), ("rs", 0), ("rs", 1)]
    paths = write_outputs(results, tmp_path)
    rows = json.loads(paths["json"].read_text())
    assert len(rows) == 4 and all(r["sim_time_s"] <= 20 for r in rows)
    table = paths["table"].read_text()
    assert "| empty_home_1 |" in table and "nf area (m2)" in table
    assert (tmp_path / "area_empty_home_1.png").stat().st_size > 0
    # improvement columns appear once a learned planner is in the results
    for r in results[:2]:
        r.planner = "l2e:x"
    assert "minimum improve" in markdown_table(results)


def test_bench_rejects_bad_arguments(capsys):
    assert main(["bench", "--homes", "nowhere_home", "--seeds", "1"]) == 2
    assert "unknown home 'nowhere_home'" in capsys.readouterr().err
    assert main(["bench", "--homes", "empty_home_1", "--planners", "nf,xx", "--seeds", "1"]) == 2
    assert "unknown planner 'xx'" in capsys.readouterr().err
    assert main(["bench", "--homes", "empty_home_1", "--seeds", "ten"]) == 2
    assert "--seeds expects" in capsys.readouterr().err
