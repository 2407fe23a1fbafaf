"""One module per ``harness`` subcommand (found by :func:`harness.cli.build_parser`)."""
