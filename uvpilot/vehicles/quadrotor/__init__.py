"""The quadrotor kind; its shipped airframes are in airframes/."""
