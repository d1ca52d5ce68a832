"""Errors the user sees as one line (file, element, reason), exit code 2."""


class CodegenError(Exception):
    """Bad input to the code generator; str() is the one-line message."""

    def __init__(self, file, element, reason):
        self.file = str(file)
        self.element = element
        self.reason = reason
        super().__init__(f"{self.file}: {element}: {reason}")
