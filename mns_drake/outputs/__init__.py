"""What a run writes and reads back: scoring, the report, figures, signals,
headline numbers and comparisons."""
