"""Rerun recordings (rerun-sdk 0.41); the only package of lyodrum that imports rerun.

``estimate`` records the time series and the water-content histogram of a reduced-model run;
``dem`` the beads and the drum of a DEM run. Both write on the process-time
timeline ``PROCESS_TIME`` where thermal figures are concerned, without a viewer and without the
automatic wall-clock timeline or recording properties (so a file holds only what was logged).
Files are written under a temporary name beside the target and moved into place when complete.
"""
from __future__ import annotations

import uuid

PROCESS_TIME = "process_time"
APPLICATION_ID = "lyodrum"


def new_stream(recording_id: str | None = None):
    """A ``rerun.RecordingStream`` that logs nothing of its own (no properties, no log time)."""
    import rerun as rr

    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id or str(uuid.uuid4()),
                             send_properties=False)
    rec.set_log_time_enabled(False)
    return rec


def close_stream(rec, timeout_s: float = 300.0) -> None:
    """Flush everything logged to ``rec``'s sink and detach it, so its file is complete."""
    rec.flush(timeout_sec=timeout_s)
    rec.disconnect()
