"""Transports and decoders that turn device bytes (or recorded logs) into contact samples.

Every transport shares one contract (``start / poll / stop``) and yields
``touchframe.events.Contact`` samples; replaying a recorded touch log is just another
transport (``devices.logreplay``).  HID digitizers, serial controllers and mouse emulation
arrive with the devices issue.
"""
