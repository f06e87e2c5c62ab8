"""The two kinds of failure the CLI reports in one line (docs: DESIGN.md, CLI conventions)."""


class BadInput(Exception):
    """Bad usage, ranges, paths or files given by the user: exit code 2, nothing written."""


class RunFailed(Exception):
    """The run could not go on (device lost, stream unusable): exit code 1, data kept."""
