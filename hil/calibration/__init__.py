"""Identify a rig from its recorded traces (`hil calibrate`, issue 21)."""
