"""Errors a user can cause: a bad run spec, problem or config."""


class SpecError(ValueError):
    """A run spec, problem or config value is invalid.

    ``key`` names the offending key (dotted for nested keys, e.g. ``boundary.x-.type``)
    so that the message can point the user at the exact place to fix.
    """

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(f"{key}: {message}" if key else message)
