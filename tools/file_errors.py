"""An input-file error that names the file and line, shared by the CFD export and Nastran readers."""


class FileLineError(ValueError):
    """Bad input in a file; ``str()`` is one line ``path:line: message`` (``path: message`` without a line)."""

    def __init__(self, path, line, message):
        self.path = str(path)
        self.line = line
        self.message = message
        where = self.path if line is None else "%s:%d" % (self.path, line)
        super().__init__("%s: %s" % (where, message))
