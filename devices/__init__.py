"""Transports and decoders that turn device bytes (or recorded logs) into contact samples.

Every transport keeps one contract (``base``: ``start / poll / stop``) and yields
``touchframe.events.Contact`` samples, and a ``DeviceStatus`` when a device is lost or back;
``open`` turns a ``--device`` spec into a transport. What is here:

- ``hid``: HID digitizers (the SMART Board, any multitouch screen) decoded from their own
  report descriptor; the hidapi transport; hid-recorder files;
- ``serial``: serial touch controllers over pyserial (Wacom W8001/ISDv4, Elo SmartSet);
- ``mouse``: mouse emulation, one mouse playing two fingers on a desktop;
- ``logreplay``: a recorded touch log replayed as a device;
- ``record`` (``touchframe record``) and ``bench`` (``touchframe bench devices``).
"""
