"""The progress bar of long runs (sweeps, transients, frequency responses): on stderr, on a terminal once a run takes 2 s."""

import sys

from tqdm import tqdm

from .errors import InputTypeError


def checked_progress(owner, progress):
    """``progress`` if it is True, False or None, else an InputTypeError naming ``owner``."""
    if progress is not None and not isinstance(progress, bool):
        raise InputTypeError(f"{owner}: progress must be True, False or None (on a terminal, for runs of more than 2 s), got {progress!r}")
    return progress


def progress_bar(owner, progress, total, unit):
    """A tqdm bar of ``total`` ``unit``s, or None where there is none.

    Parameters
    ----------
    owner : str
        The function named in errors and on the bar.
    progress : bool or None
        None: on a terminal, once the run has taken 2 s; True: always; False: never.
    total : int
        The number of steps.
    unit : str
        What a step is ("point", "step", "frequency").

    Returns
    -------
    tqdm.tqdm or None
    """
    if checked_progress(owner, progress) is False:
        return None
    automatic = progress is None
    return tqdm(total=total, desc=owner, unit=unit, file=sys.stderr, disable=None if automatic else False, delay=2.0 if automatic else 0.0, dynamic_ncols=True)


def tracked(owner, progress, values, unit):
    """Iterate over ``values`` (a sequence) with a :func:`progress_bar` of them, closed at the end."""
    bar = progress_bar(owner, progress, len(values), unit)
    if bar is None:
        yield from values
        return
    try:
        for value in values:
            yield value
            bar.update()
    finally:
        bar.close()
