"""Exceptions that carry a reason a user can act on."""


class InputError(ValueError):
    """Bad input: names the field (dotted path) and what is wrong with it."""

    def __init__(self, field: str, message: str):
        self.field = field
        self.reason = message
        super().__init__(f"{field}: {message}" if field else message)


class CorrectionFailed(RuntimeError):
    """A symmetry path correction could not reach the goal; ``reason`` says why."""

    def __init__(self, reason: str, result=None):
        self.reason = reason
        self.result = result
        super().__init__(reason)
