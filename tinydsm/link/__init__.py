"""The robot's pose link as both ends see it: the frames the host sends (frame.py), the log
lines the firmware prints (log.py) and its motor PWM levels (pwm.py)."""
