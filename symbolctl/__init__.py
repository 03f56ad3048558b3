"""symbolctl: teach a robot arm skills by demonstration and plan with them."""

__version__ = "0.1.0"
