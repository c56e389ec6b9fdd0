"""The attitude_ctrl block."""
