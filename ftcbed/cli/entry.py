"""The `ftcbed` console script (pyproject.toml's [project.scripts]) and `python -m ftcbed`:
main() installs the SIGINT / SIGTERM handling first and only then imports the command line
(ftcbed.cli.main and its command modules: docs/cli.md), so a signal while it imports ends the
command as one later does: one line on stderr, exit 130 / 143 (ExitCode), never a traceback
(docs/cli.md). Its SIGTERM handler stays installed until ftcbed.cli.main.main replaces it
(no moment with SIGTERM's default, which ends the process without the line). Imports only
signal at the top; the rest is imported under the handlers."""
import signal


def main() -> int:
    """Run the `ftcbed` command on sys.argv; its exit code (an ExitCode)."""
    seen: list[int] = []

    def on_signal(signum, frame):
        seen.append(signum)
        raise KeyboardInterrupt

    old_term = signal.signal(signal.SIGTERM, on_signal)
    # a Ctrl-C ignored by the caller (nohup, a background job) stays ignored
    old_int = signal.signal(signal.SIGINT, on_signal) \
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler else None
    try:
        try:
            from ftcbed.cli.main import main as run_command  # lazy: the import under the handlers
        finally:   # SIGINT back to Python's handler, the only one ftcbed.cli.main takes over;
            if old_int is not None:       # a Ctrl-C until then raises KeyboardInterrupt: below
                signal.signal(signal.SIGINT, old_int)
        code = run_command()              # replaces on_signal for SIGTERM, puts it back after
        signal.signal(signal.SIGTERM, old_term)
        return code
    except KeyboardInterrupt as e:        # the import, or between two handlers, interrupted
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # one line, even on a second Ctrl-C
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        from ftcbed.cli.exits import interrupted  # lazy: after the signal (enum, sys)
        # ftcbed.cli.main's handlers raise Interrupted(signum); this one's, a bare interrupt
        by = getattr(e, "signum", seen[-1] if seen else signal.SIGINT)
        return interrupted("SIGTERM" if by == signal.SIGTERM else "SIGINT")
