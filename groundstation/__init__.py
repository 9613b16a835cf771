"""Ground station for pattern-forming drone swarms planned with GRF-MPPI."""

__version__ = "0.1.0"
