"""Subcommands of the `hab` CLI: one module per stage, each with `register(subparsers)`.

A subcommand parses its arguments, loads the config with `hab.commands.common.add_config_arg`
and calls one library function; it holds no logic of its own.

May import: every layer of hab (it is a front end).
"""
