"""Perception: what the robot knows from its sensors."""
