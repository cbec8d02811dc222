"""The host end of a real robot's pose link (``tinydsm link``).

A pose source (``sources``: a replayed file, an ArUco camera in ``aruco``, or the
pymunk world in ``sim``) gives timestamped pose packets in the pose domain, or
"lost" when it has none; the session (``session``) sends them to the firmware as
frames over a serial port (``port``) and reads the firmware's log back.
``calibration`` holds the camera's calibration file and ``synthetic`` renders
markers and boards through a known camera, for tests and the accuracy bench.
"""
