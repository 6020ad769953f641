"""The driver's stages, one module each, in the order they run: calibrate, train,
evaluate, llm, sb3 and report."""
