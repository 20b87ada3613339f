"""The only FGFDMExec constructor (`new_exec`: silenced, dt set before load_model) and
`c_stdout_silenced`, which sends JSBSim's C++ output to /dev/null for a block. The lowest
module of fdm/jsbsim/: it imports nothing of ftcbed."""
from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile

import jsbsim


@contextlib.contextmanager
def c_stdout_silenced(captured: list | None = None):
    """Send the process's file descriptor 1 away for the block (JSBSim's C++ output: trim
    messages, a foreign aircraft's load-time warnings): to /dev/null, or, with `captured`
    (a list), to a temporary file whose text is appended to it at the end (e.g. the reason
    JSBSim gives for a failed trim)."""
    sys.stdout.flush()
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):  # what JSBSim's logger prints from Python
        try:
            fd = sys.__stdout__.fileno()  # type: ignore[union-attr]  # None: the AttributeError below
        except (AttributeError, OSError, ValueError):  # no real stdout: nothing more to do
            try:
                yield
            finally:
                if captured is not None:
                    captured.append(buf.getvalue())
            return
        saved = os.dup(fd)
        sink = tempfile.TemporaryFile("w+") if captured is not None else open(os.devnull, "w")
        try:
            with sink:
                os.dup2(sink.fileno(), fd)
                try:
                    yield
                finally:
                    os.dup2(saved, fd)
                    if captured is not None:
                        sink.seek(0)
                        captured.append(buf.getvalue() + sink.read(65536))
        finally:
            os.close(saved)


def new_exec(root, aircraft_path: str, engine_path: str, systems_path: str, model: str,
          dt_s: float | None) -> jsbsim.FGFDMExec:
    """The only FGFDMExec constructor (silenced; dt before load_model)."""
    # JSBSim prints its banner from the constructor unless JSBSIM_DEBUG says otherwise;
    # set_debug_level(0) then silences everything else.
    os.environ.setdefault("JSBSIM_DEBUG", "0")
    jsbsim.FGJSBBase().debug_lvl = 0  # no start-up banner on stdout (it is the CLI's)
    fdm = jsbsim.FGFDMExec(str(root), None)
    fdm.set_debug_level(0)
    fdm.set_aircraft_path(aircraft_path)
    fdm.set_engine_path(engine_path)
    fdm.set_systems_path(systems_path)
    if dt_s is not None:
        fdm.set_dt(float(dt_s))
    if not fdm.load_model(model):
        raise RuntimeError(f"JSBSim could not load aircraft {model!r} from {root}")
    return fdm
