"""A log and what its numbers mean: the settle rule, the conventions settled once from flags or
keywords, the layout and the data, the field check against the Earth's model, and the
:class:`~sensorframes.log.recording.Recording` (NumPy only)."""
