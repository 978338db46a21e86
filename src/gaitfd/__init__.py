"""gaitfd: underactuated control-based forward dynamics of captured human gait."""

__version__ = "0.1.0"
