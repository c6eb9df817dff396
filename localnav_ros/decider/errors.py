"""The decider subpackage's one exception type."""


class DeciderError(Exception):
    """A decider could not be built or could not answer.

    Raised for a missing or corrupt model file, a grammar that llama.cpp would crash on, a
    prompt that does not fit the model's context, an unreachable endpoint after its retries,
    or a replay key that was never recorded. The message names the offending value and the
    remedy.
    """
