"""Reading pose logs: MCAP containers, message decoders, demonstration events."""
