"""Resume from the newest checkpoint that can be read, saying which newer ones could not.

A checkpoint is written to a temp name and renamed, so a crash never leaves a torn one; a damaged
disk, a bad copy or a person can. Then the previous checkpoint (the newest keep_checkpoints are
kept) is the one to go on from: a resume must not stop on a file it does not need, nor start from
zero while good checkpoints exist.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from parkzero.learning.checkpoint import CheckpointError, list_checkpoints, read_checkpoint
from parkzero.learning.learner import Learner
from parkzero.learning.replay import ReplayCursor


def load_newest_valid(
    learner: Learner, directory: str | os.PathLike
) -> tuple[Path, ReplayCursor] | None:
    """Load the newest readable checkpoint into learner; (its path, its replay cursor).

    None if there is no checkpoint. Each unreadable newer one is named on stderr and left in
    place (the next checkpoint of that step replaces it). CheckpointError if none is readable;
    a readable checkpoint that does not fit the learner (another config) raises at once, since an
    older one of the same run would not fit either.
    """
    found = list_checkpoints(directory)
    skipped: list[str] = []
    for path in reversed(found):
        try:
            read_checkpoint(path)
        except CheckpointError as err:
            skipped.append(path.name)
            print(
                f"parkzero: checkpoint {path} {err.problem}; trying the one before it",
                file=sys.stderr,
                flush=True,
            )
            continue
        cursor = learner.load_checkpoint(path)
        if skipped:
            print(
                f"parkzero: resuming from {path.name} (step {learner.step}), the newest readable "
                f"checkpoint; skipped {', '.join(skipped)}",
                file=sys.stderr,
                flush=True,
            )
        return path, cursor
    if found:
        raise CheckpointError(directory, f"no readable checkpoint: {', '.join(skipped)}")
    return None
