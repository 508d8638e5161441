"""A held block keeps a signal for its end, or for the block's own check, where stopping is safe."""

from __future__ import annotations

import os
import signal

import pytest

from sim2d import interrupts


def test_a_signal_in_a_held_block_is_raised_at_its_check_not_where_it_came():
    reached = []
    with pytest.raises(KeyboardInterrupt), interrupts.held() as hold:
        hold.check()  # nothing yet
        os.kill(os.getpid(), signal.SIGINT)
        reached.append("after the signal")  # the interpreter did not stop here ...
        hold.check()  # ... but here
        reached.append("after the check")
    assert reached == ["after the signal"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # put back


def test_a_signal_not_checked_is_raised_when_the_block_ends():
    with pytest.raises(interrupts.Terminated), interrupts.held():
        os.kill(os.getpid(), signal.SIGTERM)
