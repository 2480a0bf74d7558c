"""``touchframe devices …``: the digitizers attached, and hid-recorder files decoded."""
