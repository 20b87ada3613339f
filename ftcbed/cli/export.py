"""`ftcbed export RECORD.npz --tlog OUT.tlog`: a record as a MAVLink telemetry log."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ftcbed.cli.common import (
    BadInput, ExitCode, Formatter, check_file_out, load_record, para)
from ftcbed.cli.common import short_path


def register(sub) -> None:
    """Add `export` to the sub-parsers."""
    e = sub.add_parser("export", formatter_class=Formatter,
                       help="convert a record.npz into a MAVLink .tlog",
                       description=para("Write a MAVLink 2 telemetry log (.tlog) of a run "
                                         "record (QGroundControl, MAVExplorer, UAV Log Viewer)."))
    e.add_argument("record", metavar="RECORD.npz", help="record written by 'ftcbed run'")
    e.add_argument("--tlog", required=True, metavar="OUT.tlog", help="output .tlog path")
    e.add_argument("--rate-hz", type=float, metavar="HZ",
                   help="fast-message rate (default: the run's, 50 Hz)")
    e.add_argument("--telemetry-rate", type=float, metavar="HZ",
                   help="NAMED_VALUE_FLOAT rate, 0 = none (default: the run's, 10 Hz)")
    e.add_argument("--force", action="store_true", help="replace an existing OUT.tlog")
    e.set_defaults(func=cmd_export)


def cmd_export(args) -> ExitCode:
    from ftcbed.outputs.telemetry import TelemetryConfig, write_tlog  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
    arrays, meta = load_record(args.record)
    flags = {"rate_hz": "--rate-hz", "named_value_rate_hz": "--telemetry-rate"}
    overrides = {k: v for k, v in (("rate_hz", args.rate_hz),
                                   ("named_value_rate_hz", args.telemetry_rate)) if v is not None}
    try:
        cfg = TelemetryConfig.from_meta(meta, **overrides)
    except (ValueError, TypeError) as e:
        key = str(e).split(":", 1)[0]
        where = flags[key] if key in overrides else f"{args.record}: meta telemetry"
        raise BadInput(f"{where}: {e}") from None
    out = check_file_out(Path(args.tlog), "--tlog")
    if out.exists() or out.is_symlink():
        try:
            same = os.path.samefile(out, args.record)
        except OSError:
            same = False
        if same:
            raise BadInput(f"--tlog {out}: is the input record {args.record}; "
                           "give another file")
        if not args.force:
            raise BadInput(f"--tlog {out}: exists (use --force to replace it)")
    tmp = None
    try:                                 # a temporary file beside it, renamed over it
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name[:200]}.", suffix=".tmp",
                                   dir=out.parent if str(out.parent) else ".")
        os.close(fd)
        counts = write_tlog(arrays, meta, Path(tmp), cfg)
        os.chmod(tmp, 0o644)
        os.replace(tmp, out)             # a symlink at --tlog is replaced, not written through
        tmp = None
    except ValueError as e:              # a record the writer cannot read (t_s, shapes)
        raise BadInput(f"{args.record}: {e}") from None
    except (OSError, MemoryError) as e:  # exit 3: the outputs could not be written
        from ftcbed.outputs.write import OutputError  # lazy: start-up budget: `ftcbed --help` imports this module, not this import
        why = getattr(e, "strerror", None) or str(e) or type(e).__name__
        raise OutputError(f"--tlog {short_path(out)}: could not write it ({why}); "
                          "nothing was written") from None
    finally:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
    print(f"wrote {out}: {sum(counts.values())} messages "
          f"({', '.join(f'{k} {v}' for k, v in sorted(counts.items()))})")
    return ExitCode.OK
