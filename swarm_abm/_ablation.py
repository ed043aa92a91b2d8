"""TEMPORARY (issue 18 ablation): SWARM_ABM_ABLATE=name,... reverts single mechanisms."""

import os

OFF = frozenset(os.environ.get("SWARM_ABM_ABLATE", "").split(","))
LIGHT_ORIGIN = "light" not in OFF
RADIO_DELAY = "radio" not in OFF
LANDMARK_LAG = "landmark" not in OFF
REST_ZERO = "rest" not in OFF
WHEELS = "wheels" not in OFF
STRICT = "strict" not in OFF
CIRCLE = "circle" not in OFF
SIZES = "sizes" not in OFF
