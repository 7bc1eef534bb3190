"""The one exception type the CLI turns into a one-line error and an exit code."""


class UserError(Exception):
    """Bad input or a failed run, told to the user in one line.

    Parameters
    ----------
    message : str
        One line: what is wrong and what is allowed.
    exit_code : int
        The process exit code (2 for bad input, 1 for a failed run, 3 for a run that stopped at
        a time limit).
    """

    def __init__(self, message, exit_code=2):
        super().__init__(message)
        self.exit_code = exit_code
