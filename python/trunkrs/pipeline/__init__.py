"""trunkrs.pipeline: the pick-up experiment end to end (paper §5.2, Fig. 13), its digital twin,
and model identification from recorded motion.

- :mod:`~trunkrs.pipeline.pickup` — snapshot → scene → plan → execute while recording → track
  → report, one artefact per step in a run folder that resumes (:mod:`~.rundir`);
- :mod:`~trunkrs.pipeline.execute` — the motor step (validate everything, then drive + record);
- :mod:`~trunkrs.pipeline.twin`, :mod:`~.sim_plant` — the simulated rig: drive emulator →
  motor model → simulator, seen by a camera rendered by :mod:`trunkrs.vision.render`;
- :mod:`~trunkrs.pipeline.report` — planned vs tracked motion, ``report.md`` and ``fig13.png``;
- :mod:`~trunkrs.pipeline.identify` — fit damping, mass, friction to a tracked tip path.

The camera itself (OpenCV's ``VideoCapture`` and a video writer) is
:mod:`trunkrs.vision.camera`. See ``docs/pipeline.md``."""

from __future__ import annotations

from trunkrs.pipeline.errors import CameraError, IdentificationError, PipelineError

__all__ = ["CameraError", "IdentificationError", "PipelineError"]
