"""The position_ctrl block."""
