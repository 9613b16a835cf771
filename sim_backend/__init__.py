"""Stand-ins for the Crazyflies and the motion-capture room."""
