"""The trainer's commands, one module per group."""
