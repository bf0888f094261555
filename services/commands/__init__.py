"""One module per ``octofleet`` subcommand; see services/cli.py."""
