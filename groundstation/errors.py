"""Errors that reach a person: each carries a message that names what is wrong."""


class InputError(Exception):
    """Bad input from a person or a file (mission, CLI argument, pattern description).

    The CLI prints the message and exits with code 2, never a traceback.
    """

    def __init__(self, message: str, *, where: str | None = None) -> None:
        self.where = where
        super().__init__(f"{where}: {message}" if where else message)
