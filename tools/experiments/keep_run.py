#!/usr/bin/env python3
"""Keeps a camdepth-train run's state in the repository, so that a run longer than a session
resumes on another machine (a fresh checkout has no runs/ folder).

usage: keep_run.py save RUN_DIR KEPT_DIR     copy RUN_DIR's last complete checkpoint to KEPT_DIR
       keep_run.py restore KEPT_DIR RUN_DIR  put it back where camdepth-train resumes from it

A kept state is one checkpoint: the weights (checkpoint.safetensors), the optimizer's state
(optimizer-STEP.pt), the weight average where the run has one (average.safetensors), all of the
same step, and the log up to that step, thinned to every THIN-th training step (20) and every
validation. camdepth-train derives each step's batch from its seed and the step alone, so a run
restored from it goes on exactly as the saved one would have.
"""
import json
import shutil
import struct
import sys
from pathlib import Path

THIN = 20
WEIGHTS = "checkpoint.safetensors"
AVERAGE = "average.safetensors"
LOG = "log.jsonl"


def fail(message):
    print(f"keep_run.py: {message}", file=sys.stderr)
    sys.exit(2)


def step_of(model_file):
    """The step in a safetensors file's metadata, as camdepth-train writes it."""
    with open(model_file, "rb") as f:
        size = struct.unpack("<Q", f.read(8))[0]
        header = json.loads(f.read(size))
    try:
        return int(header["__metadata__"]["step"])
    except (KeyError, ValueError):
        fail(f"{model_file} names no training step: not a camdepth-train checkpoint")


def checkpoint_step(run):
    """The step of run's complete checkpoint, or None where it has none."""
    if not (run / WEIGHTS).exists():
        return None
    step = step_of(run / WEIGHTS)
    if not (run / f"optimizer-{step}.pt").exists():
        fail(f"{run} has weights of step {step} but not their optimizer-{step}.pt")
    if (run / AVERAGE).exists() and step_of(run / AVERAGE) != step:
        fail(f"{run}: {AVERAGE} is not of the checkpoint's step {step}")
    return step


def thinned_log(lines, step):
    """The records up to step: the last of each, every THIN-th training step and every
    validation, in step order (a validation after the training record of its step)."""
    kept = {}
    last_training = None
    for line in lines:
        if not line.strip():
            continue
        record = json.loads(line)
        validation = "validation" in record
        at = record["step"]
        # Training records count steps from 0, validations the steps done.
        if at > step or (not validation and at >= step):
            continue
        kept[(at, validation)] = record
        if not validation:
            last_training = at if last_training is None else max(last_training, at)
    return [
        json.dumps(record, sort_keys=True)
        for (at, validation), record in sorted(kept.items())
        if validation or at % THIN == 0 or at == last_training
    ]


def copy_state(source, target, step):
    """Copies one checkpoint's files, each through a temporary name, the weights last: a copy
    cut short leaves no weights of a step whose optimizer state is missing."""
    target.mkdir(parents=True, exist_ok=True)
    files = [f"optimizer-{step}.pt"]
    if (source / AVERAGE).exists():
        files.append(AVERAGE)
    files.append(WEIGHTS)
    for old in target.glob("optimizer-*.pt"):
        if old.name != files[0]:
            old.unlink()
    for name in files:
        shutil.copyfile(source / name, target / (name + ".tmp"))
        (target / (name + ".tmp")).replace(target / name)
    log = source / LOG
    records = thinned_log(log.read_text().splitlines() if log.exists() else [], step)
    (target / (LOG + ".tmp")).write_text("".join(r + "\n" for r in records))
    (target / (LOG + ".tmp")).replace(target / LOG)


def main(argv):
    if len(argv) != 4 or argv[1] not in ("save", "restore"):
        fail("usage: keep_run.py save RUN_DIR KEPT_DIR | restore KEPT_DIR RUN_DIR")
    source, target = Path(argv[2]), Path(argv[3])
    step = checkpoint_step(source)
    if step is None:
        fail(f"{source} has no checkpoint ({source / WEIGHTS})")
    there = checkpoint_step(target)
    if there is not None and there > step:
        fail(f"{target} is further on (step {there}) than {source} (step {step}): not overwritten")
    copy_state(source, target, step)
    # A training run that checkpoints during the copy mixes two steps: pause it (kill -STOP).
    if checkpoint_step(target) != step or checkpoint_step(source) != step:
        fail(f"{source} wrote a new checkpoint during the copy: pause its training and retry")
    print(f"{argv[1]}d step {step}: {source} -> {target}")


if __name__ == "__main__":
    main(sys.argv)
