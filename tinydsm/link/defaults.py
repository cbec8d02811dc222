"""The link's defaults, each defined once: the session's timing (``session.LinkSettings``), the
markers (``aruco.MarkerSetup``) and the calibration board (``calibrate.BoardSpec``) take theirs
from here, and so does ``tinydsm link``'s parser. The module imports nothing, so the parser
reads them at ``--help`` without importing numpy, OpenCV or the session.
"""

from __future__ import annotations

__all__ = ["SETTLE_MS", "REPLAY_RATE_HZ", "MARKER_DICTIONARY", "MARKER_ID", "MARKER_MM", "WORLD_MARKER_MM",
           "WORLD_MARKER_POSE", "BOARD_SQUARES", "BOARD_SQUARE_MM", "BOARD_MARKER_MM", "BOARD_DICTIONARY"]

# -- the session (docs/link.md, "Pacing") --------------------------------------------------------
#: After an action's tau (and the boot), before a pose is sent: the robot rests.
SETTLE_MS = 150
#: A replayed or simulated source's frame rate, a camera's (a live one has its own).
REPLAY_RATE_HZ = 30.0

# -- the markers the camera sees ------------------------------------------------------------------
#: The cv2.aruco predefined dictionary of the markers.
MARKER_DICTIONARY = "DICT_4X4_50"
#: The robot's marker, and its side: the black square's edge, mm.
MARKER_ID = 0
MARKER_MM = 25.0
#: The world marker's side, mm (a large one fixes the frame well: docs/link.md), and where it lies
#: in the arena: x, y mm, psi deg.
WORLD_MARKER_MM = 120.0
WORLD_MARKER_POSE = (0.0, 0.0, 0.0)

# -- the ChArUco board of a calibration -----------------------------------------------------------
#: Squares across and down, the square's and the marker's sides as printed, mm, and its markers.
BOARD_SQUARES = (7, 5)
BOARD_SQUARE_MM = 30.0
BOARD_MARKER_MM = 22.0
BOARD_DICTIONARY = "DICT_5X5_100"
