"""The examples' short mode: `SIM2D_EXAMPLES_SHORT=1` (the test suite's) runs each in seconds."""

import os

SHORT = os.environ.get("SIM2D_EXAMPLES_SHORT") == "1"


def periods(full: int, short: int = 20) -> str:
    """A `run.duration` override of `full` control periods of 1 s, or `short` in the short mode."""
    return f"run.duration={short if SHORT else full}"
