"""What the `gs bench` commands share: their common flags, the checks of their values, the console and the
progress bar. Each bench module imports from here; groundstation.cli.bench_cmd puts the commands on `gs bench`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Optional

import torch
import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from groundstation.cli.device_option import check_device
from groundstation.errors import InputError
from groundstation.experiments.allocator import keep_freed_memory
from groundstation.limits import SEED_MAX
from groundstation.output_paths import writable_dir_option

console = Console()


def names(value: str, allowed: tuple[str, ...], flag: str) -> list[str]:
    """A comma-separated flag value, each name one of `allowed`."""
    listed = [v.strip() for v in value.split(",") if v.strip()]
    bad = [n for n in listed if n not in allowed]
    if bad or not listed:
        raise InputError(f"expected a comma-separated list of {', '.join(allowed)}, found {value!r}", where=flag)
    return listed


def positive(value: int, flag: str) -> int:
    if value <= 0:
        raise InputError(f"expected a positive whole number, found {value}", where=flag)
    return value


def use_threads(value: int | None) -> None:
    """Set the CPU threads, and keep large freed tensors in the heap (see experiments.allocator)."""
    if value is not None:
        torch.set_num_threads(positive(value, "--threads"))
    keep_freed_memory()


def progress_bar() -> Progress:
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    TimeRemainingColumn(), console=console, transient=False)


def seed_option(help_text: str) -> Any:
    """A bench's --seed (typer.Option): a whole number in 0..SEED_MAX, checked by typer when the command line is
    read (exit code 2, naming --seed) and so before any work starts."""
    return typer.Option(help=help_text, min=0, max=SEED_MAX)


# the defaults stay with each command (`device: DeviceOpt = "cpu"`): they differ from bench to bench
DeviceOpt = Annotated[str, typer.Option(help="Torch device (cpu, cuda[:index]).", callback=check_device)]
ThreadsOpt = Annotated[Optional[int], typer.Option(help="Torch CPU threads (default: torch's choice).")]
PlotsOpt = Annotated[bool, typer.Option(help="Write the pictures (PNG).")]
SamplesOpt = Annotated[int, typer.Option(help="K, sampled control sequences per agent and cycle.")]
OutOpt = Annotated[Path, typer.Option(
    help="Directory for the results: the bench's NAME.json and NAME.md (NAME: formation, sysu, ...) and its "
         "pictures.", callback=writable_dir_option)]
