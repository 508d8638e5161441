"""The `sim2d` command's entry point: Ctrl-C and SIGTERM are one line from its first moment on.

The command line (`sim2d.cli`) imports numpy, scipy, matplotlib and more,
which takes about a second; a signal in that second would otherwise print
a traceback. Nothing has run then, so it ends the command with exit code
130 and one line.
"""

from __future__ import annotations

import sys

from sim2d import interrupts


def main() -> int:
    """Install the signal handling, then run the command line."""
    interrupts.install()
    try:
        from sim2d.cli import main as command_line
    except KeyboardInterrupt as exc:
        print(f"sim2d: {str(exc) or 'interrupted'} before anything ran", file=sys.stderr)
        return 130
    return command_line()


if __name__ == "__main__":
    sys.exit(main())
