"""What a run writes: the output folder, figures, telemetry, the summary line."""
