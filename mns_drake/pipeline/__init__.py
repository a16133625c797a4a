"""The run's phases (babbling, association, recall) and the experiments built
on them (a run, a saved model recalled, the re-scoring replay, the view-
tuning curve)."""
