"""Where the driver's runs and cells live, what they are named, and their seeds."""

from pathlib import Path

from skylane_research.reproduce import layout


def test_a_run_is_named_after_its_learner_and_the_shield_it_trained_under():
    assert layout.run_name("ddqn") == "ddqn"
    assert layout.run_name("ddqn", "ttc") == "ddqn-trained-ttc"


def test_training_runs_live_under_work_and_their_published_copies_under_out(make_args):
    args = make_args(work=Path("/w"), out=Path("/o"))
    assert layout.train_dir(args, 5, 0, "ddqn") == Path("/w/train/u5/seed0/ddqn")
    assert layout.train_dir(args, 40, 2, "ddqn", "ttc") == Path("/w/train/u40/seed2/ddqn-trained-ttc")
    assert layout.published_dir(args, 5, 1, "envelope", "none") == Path("/o/curves/u5/envelope-seed1")
    assert layout.published_dir(args, 5, 1, "ddqn", "ttc") == Path("/o/curves/u5/ddqn-trained-ttc-seed1")
    assert layout.sb3_dir(args, 2) == Path("/o/sb3/seed2")


def test_eval_cells_are_named_by_both_shields_and_keyed_by_density_and_seed(make_args):
    args = make_args(work=Path("/w"))
    assert layout.eval_dir(args, "none", "ttc", 10, 1) == Path("/w/eval/ttc/u10-seed1")
    assert layout.eval_dir(args, "ttc", "ttc", 5, 0) == Path("/w/eval/trained-ttc-ttc/u5-seed0")


def test_seeds_are_far_apart_and_evaluation_never_reuses_a_training_seed():
    assert [layout.train_seed(k) for k in range(3)] == [100_000, 200_000, 300_000]
    assert [layout.eval_seed(k) for k in range(3)] == [42, 10_042, 20_042]


def test_eval_episodes_are_split_over_the_seeds_rounding_up(make_args):
    assert layout.episodes_per_seed(make_args(eval_episodes=200, seeds=3)) == 67
    assert layout.episodes_per_seed(make_args(eval_episodes=4, seeds=2)) == 2


def test_the_grid_holds_every_method_per_shield_and_the_shield_trained_learners(make_args):
    args = make_args(methods=["sumo", "ddqn", "envelope"], train_shielded=["ddqn", "rule"])
    assert layout.learners(args) == ["ddqn", "envelope"]
    assert layout.training_runs(args) == [("ddqn", "none"), ("envelope", "none"), ("ddqn", "ttc")]
    assert layout.eval_cells(args) == [("none", "none", ["sumo", "ddqn", "envelope"]),
                                       ("none", "ttc", ["sumo", "ddqn", "envelope"]),
                                       ("ttc", "ttc", ["ddqn"])]


def test_without_shield_trained_learners_the_grid_has_no_trained_cell(make_args):
    args = make_args(methods=["rule", "ddqn"], train_shielded=[], shields=["none"])
    assert layout.eval_cells(args) == [("none", "none", ["rule", "ddqn"])]


def test_each_llm_server_and_model_gets_its_own_work_dir(make_args):
    args = make_args(work=Path("/w"))
    assert layout.llm_work(args) == Path("/w/llm/bundled")
    served = make_args(work=Path("/w"), llm_base_url="http://gpu:8000/v1", llm_model="llama-3")
    assert layout.llm_work(served) == Path("/w/llm/http-gpu-8000-v1-llama-3")
    unnamed = make_args(work=Path("/w"), llm_base_url="http://gpu:8000/v1")
    assert layout.llm_work(unnamed) == Path("/w/llm/http-gpu-8000-v1-default-model")


def test_the_llm_cells_cover_the_grid_on_a_server_and_one_cell_on_the_bundled_model(make_args):
    served = make_args(uavs=[5, 40], stations=[5, 10], llm_base_url="http://x", llm_episodes=3)
    assert layout.llm_plan(served) == ([5, 40], [5, 10], 3)
    assert layout.llm_plan(make_args(uavs=[5, 40])) == ([5], [10], 2)


def test_a_run_is_evaluated_by_its_best_greedy_policy_when_it_kept_one(tmp_path):
    run = tmp_path / "ddqn"
    (run / "checkpoint").mkdir(parents=True)
    (run / "checkpoint" / "rl-manifest.json").write_text("{}")
    assert layout.evaluated_policy(run) == run / "checkpoint"
    (run / "best").mkdir()
    assert layout.evaluated_policy(run) == run / "checkpoint", "an empty best/ is not a policy"
    (run / "best" / "rl-manifest.json").write_text("{}")
    assert layout.evaluated_policy(run) == run / "best"
