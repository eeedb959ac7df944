"""The command line's writers per run kind: tables, files and figures of one result."""
