"""Subcommands of ``repro``; one module per command."""
