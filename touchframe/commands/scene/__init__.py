"""``touchframe scene …``: scene files, checked and written."""
