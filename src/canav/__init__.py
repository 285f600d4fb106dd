"""canav — cellular-automata robot navigation with odometry calibration."""
__version__ = "0.1.0"
