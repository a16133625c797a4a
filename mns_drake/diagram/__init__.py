"""The block diagram: a scenario wired into Drake systems (the scene, the
brain sub-diagram, the loggers), and its drawings."""
