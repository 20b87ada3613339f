"""How a command ends: the process exit codes (ExitCode) and the one line a signal that
stops a command before it has written anything prints (docs/cli.md). Imports enum and sys
only: the console script's entry (ftcbed.cli.entry) reads it while nothing else is loaded."""
from __future__ import annotations

import enum
import sys


class ExitCode(enum.IntEnum):
    """The process exit status of a command (docs/cli.md); `meaning` is its line in
    `ftcbed --help`."""

    OK = 0
    TERMINATED = 1
    BAD_INPUT = 2
    OUTPUT = 3
    SIGINT = 130
    SIGTERM = 143

    @property
    def meaning(self) -> str:
        """What this exit status says (one line of `ftcbed --help`)."""
        return _MEANINGS[self.name]


#: ExitCode member name -> its meaning (every member has one: `ftcbed --help` lists them)
_MEANINGS = {
    "OK": "the flight(s) completed",
    "TERMINATED": "a flight was terminated (diverged, ground impact, stall, overspeed; its "
                  "outputs are still written, up to the termination) or a run failed",
    "BAD_INPUT": "bad input: scenario, --set, flag or output path (nothing is written)",
    "OUTPUT": "the outputs could not be written",
    "SIGINT": "stopped by Ctrl-C (SIGINT)",
    "SIGTERM": "stopped by SIGTERM",
}


def interrupted(by: str) -> ExitCode:
    """Print the one line of a command stopped by `by` ("SIGINT" or "SIGTERM") outside a
    flight, on stderr; its exit code."""
    print(f"\nftcbed: interrupted ({by}): nothing more was written (an output folder is "
          "either the earlier one or a complete new one)", file=sys.stderr)
    return ExitCode.SIGTERM if by == "SIGTERM" else ExitCode.SIGINT
