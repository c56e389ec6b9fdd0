"""The reference block."""
