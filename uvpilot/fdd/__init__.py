"""Fault detection and diagnosis: fault and parameter estimators, detection and isolation decisions."""
