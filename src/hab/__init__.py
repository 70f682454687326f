"""hab: station-keeping high-altitude balloons with deep RL."""
__version__ = "0.1.0"
