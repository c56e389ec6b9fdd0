"""Shared building blocks and FMI plumbing, shipped inside every FMU."""
