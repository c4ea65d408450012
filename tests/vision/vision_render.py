"""The synthetic renderer of the vision tests now ships with the package (it also makes the
sample data of ``trunkrs demo-data``); this name is kept for the tests and the benchmark."""

from trunkrs.vision.synthetic import *  # noqa: F403
from trunkrs.vision.synthetic import (  # noqa: F401
    BOARD,
    FPS,
    HIDDEN,
    N_FRAMES,
    SQUARE,
    TILTED_POSES,
    Camera,
    Scene,
)
