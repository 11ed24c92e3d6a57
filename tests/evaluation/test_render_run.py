"""Renders of a run: a GIF of an episode with its frames."""

from PIL import Image

from l2e.evaluation.episode import evaluation_env, run_episode
from l2e.evaluation.render_run import RunRecorder


def test_an_episode_is_recorded_to_a_gif(tmp_path):
    env = evaluation_env("empty_home_1")
    recorder = RunRecorder(tmp_path / "run.gif", every=5)
    result = run_episode(env, "nf", seed=0, on_step=recorder.on_step)
    path = recorder.save(env, env._info())
    with Image.open(path) as gif:
        assert gif.format == "GIF" and gif.n_frames >= result.decisions // 5
