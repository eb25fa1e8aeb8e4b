"""The exceptions of the macrocal package."""


class Error(Exception):
    """A failure reported by macrocal's library, with its message as is.

    ``code`` names the library's status ("invalid_input", "invalid_argument",
    "not_found", "unidentifiable", "numerical", "io_error"); ``devices`` lists
    the devices the message is about (may be empty).  A fit the data cannot
    determine, a solver failure or a file that cannot be written raise
    ``Error`` itself (the command line exits with 1 for these).
    """

    def __init__(self, message, code="error", devices=()):
        super().__init__(message)
        self.message = message
        self.code = code
        self.devices = list(devices)


class InputError(Error):
    """Bad input or a bad argument: a malformed cell, a missing column, an
    unknown option or file (the command line exits with 2 for these).  The
    message names the input ("DataFrame", a file) with line and column, the
    line of a DataFrame row being its position + 2 (line 1 is the header)."""


# Status codes the command line reports with exit code 2.
_INPUT_CODES = {"invalid_input", "invalid_argument", "not_found"}


def _raise(error):
    cls = InputError if error["code"] in _INPUT_CODES else Error
    raise cls(error["message"], error["code"], error.get("devices", ()))


def _check(result):
    """The native call's result, or the exception its error dict describes."""
    if "error" in result:
        _raise(result["error"])
    return result
