"""Folders the command line writes: the Dask engine's output folder, and the staging folder of figures.

A folder is filled under a temporary name beside (or inside) its destination, named like every
temporary (:func:`~sensorframes.cli.write.temp_prefix`, so a killed run's is removed by the next),
and moved into place only when complete.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from ..errors import UsageError
from . import interrupts
from .write import created_meanwhile, remove_stale, temp_prefix


def only_parquet_files(folder: Path) -> bool:
    """Whether ``folder`` holds nothing but Parquet files (what ``--engine dask`` writes)."""
    return all(p.is_file() and p.suffix.lower() in (".parquet", ".pq") for p in folder.iterdir())


def _new_folder_mode(folder: Path) -> None:
    """Give a folder made by ``mkdtemp`` (0700) the permissions a new folder gets (0777 less the umask)."""
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(folder, 0o777 & ~mask)


@contextlib.contextmanager
def staging_folder(out: Path, overwrite: bool = True) -> Iterator[Path]:
    """A temporary folder beside ``out`` to fill; renamed to ``out`` on success.

    An existing ``out`` (with ``overwrite``) is first renamed to a temporary name, then deleted,
    so that ``out`` is always either the old folder or the new one; when another run puts its own
    folder there meanwhile (two ``--overwrite`` runs at once), that one is moved aside in turn: the
    last run to finish wins. Without ``overwrite`` a folder that appeared at ``out`` during the run
    is left alone (:class:`UsageError`). The new folder gets the permissions of a new folder.
    """
    remove_stale(out)
    try:
        staging = Path(tempfile.mkdtemp(dir=out.parent, prefix=temp_prefix(out), suffix=".part"))
    except OSError as exc:
        raise UsageError(f"{out}: cannot write in folder {str(out.parent)!r}: {exc.strerror}") from None
    try:
        yield staging
        _new_folder_mode(staging)
        _move_into_place(staging, out, overwrite)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)


def _move_into_place(staging: Path, out: Path, overwrite: bool, attempts: int = 20) -> None:
    """Rename the folder ``staging`` to ``out``, first moving an earlier output folder aside (``overwrite``)."""
    for _ in range(attempts):
        old = None
        if os.path.lexists(out):
            if not overwrite:
                raise created_meanwhile(out)
            if not (out.is_dir() and not out.is_symlink() and only_parquet_files(out)):
                raise UsageError(f"{out}: is not a folder of Parquet files any more; left as it is")
            old = Path(tempfile.mkdtemp(dir=out.parent, prefix=temp_prefix(out), suffix=".part"))
            try:
                os.replace(out, old)  # an empty folder is replaced by a folder: atomic
            except FileNotFoundError:  # another run moved it first
                pass
        try:
            os.rename(staging, out)
        except OSError as exc:  # another run's folder arrived at out meanwhile: go round again
            if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                raise
            continue
        finally:
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
        return
    raise UsageError(f"{out}: other runs keep replacing this folder; left as they made it")


@contextlib.contextmanager
def staged(folder: Path) -> Iterator[Path]:
    """A temporary folder inside ``folder`` (named like every temporary), deleted afterwards: files are
    drawn there whole, then published one by one (:func:`publish`), never written through a link."""
    remove_stale(folder / "staging")
    with interrupts.deferred():
        try:
            tmp = Path(tempfile.mkdtemp(dir=folder, prefix=temp_prefix(folder / "staging"), suffix=".part"))
        except OSError as exc:
            raise UsageError(f"{folder}: cannot write in this folder: {exc.strerror}") from None
    try:
        yield tmp
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
