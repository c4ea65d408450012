"""trunkrs.pipeline: the pick-up experiment end to end (paper §5.2, Fig. 13), its digital twin,
and model identification from recorded motion.

- :mod:`~trunkrs.pipeline.pickup` — snapshot → scene → plan → execute while recording → track
  → report, one artefact per step in a run folder that resumes (:mod:`~.rundir`);
- :mod:`~trunkrs.pipeline.camera` — the camera over OpenCV's ``VideoCapture``;
- :mod:`~trunkrs.pipeline.execute` — the motor step (validate everything, then drive + record);
- :mod:`~trunkrs.pipeline.twin`, :mod:`~.sim_plant`, :mod:`~.render` — the simulated rig: drive
  emulator → motor model → simulator; rendered camera frames;
- :mod:`~trunkrs.pipeline.report` — planned vs tracked motion, ``report.md`` and ``fig13.png``;
- :mod:`~trunkrs.pipeline.identify` — fit damping, mass, friction to a tracked tip path.

See ``docs/pipeline.md``."""

from __future__ import annotations

from trunkrs.pipeline.errors import CameraError, IdentificationError, PipelineError

__all__ = ["CameraError", "IdentificationError", "PipelineError"]
