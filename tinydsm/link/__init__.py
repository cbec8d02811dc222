"""The robot's pose link as both ends see it, and ``tinydsm link``, its host end.

The wire format both ends share is ``tinydsm.protocol`` (frames, log lines, PWM levels).
The host end: a pose source
(``sources``: a replayed file; ``aruco``: a camera; ``sim``: the pymunk world) gives
timestamped pose packets in the pose domain, or "lost" when it has none; the session
(``session``) sends them to the firmware as frames over a serial port (``port``) and
follows its log with the model in lockstep (``lockstep``). ``calibration`` is the camera's calibration
file, ``calibrate`` makes it from a ChArUco board, and ``synthetic`` renders markers and
boards through a known camera, for the tests and the accuracy bench. ``defaults`` holds the
session's, the markers' and the board's defaults, for them and for the parser.
"""
