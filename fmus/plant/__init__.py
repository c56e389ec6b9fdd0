"""The plant block."""
