"""The synthetic renderer moved into the package (``trunkrs.vision.render``, where the
digital-twin rig uses it); this module keeps ``import vision_render`` working for the vision tests
and the tracking benchmark."""

from trunkrs.vision.render import *  # noqa: F403
