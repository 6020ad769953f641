"""The methods, shields and stages the driver knows."""

LEARNERS = ("ddqn", "envelope")
LLM_METHODS = ("llm-llm", "llm-ddqn", "llm-rulemeta", "rule-llmmeta")
# Which methods ask the LLM for every UAV every step, and which for the HAPS (once
# every agents.meta_every_steps steps).
LLM_PER_UAV = {"llm-llm": True, "llm-ddqn": True, "llm-rulemeta": True, "rule-llmmeta": False}
LLM_META = {"llm-llm": True, "llm-ddqn": False, "llm-rulemeta": False, "rule-llmmeta": True}
# The policies `skylane eval` runs without an LLM server (its "unknown policy" error lists
# them all; tests/reproduce_paper.rs checks this against it). The LLM ones have a stage.
EVAL_METHODS = ("sumo", "random", "rule", "keep-lane", "rule-meta", *LEARNERS)
SHIELDS = ("none", "ttc")
STAGES = ("calibrate", "train", "eval", "llm", "sb3", "report")
# Run only when named: the report's last step on its own, from OUT's files alone.
README_STAGE = "readme"
