"""The thesis's experiments: scenario runners on one harness, and the ``uvpilot thesis-report`` engine."""
