"""Exception types. Every message is one line naming the field, the value and the allowed range."""


class NanorheoError(Exception):
    """Base class of all errors raised deliberately by nanorheo."""


class ConfigError(NanorheoError, ValueError):
    """Bad user input: a field out of range, an unknown key, a malformed file."""

    def __init__(self, field: str, value, rule: str):
        self.field, self.value, self.rule = field, value, rule
        super().__init__(f"{field} = {value!r}: {rule}")


class SimulationError(NanorheoError, RuntimeError):
    """A physical inconsistency detected during a run (NaN, particle lost), with step and ids."""


def require(condition: bool, field: str, value, rule: str) -> None:
    """Raise :class:`ConfigError` ``field = value: rule`` unless ``condition`` holds."""
    if not condition:
        raise ConfigError(field, value, rule)
