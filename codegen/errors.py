"""Errors the user sees as one line (file, element, reason), exit code 2."""

# Longest piece of an error line: a 1 MB attribute must not become a 1 MB line.
MAX_PART = 200


def short(text, limit=MAX_PART):
    """`text` on one line, cut to about `limit` characters."""
    s = " ".join(str(text).split())
    return s if len(s) <= limit else s[: limit - 20] + f"... ({len(s)} characters)"


class CodegenError(Exception):
    """Bad input to the code generator; str() is the one-line message."""

    def __init__(self, file, element, reason):
        self.file = short(file, 400)
        self.element = short(element)
        self.reason = short(reason, 2 * MAX_PART)
        super().__init__(f"{self.file}: {self.element}: {self.reason}")
