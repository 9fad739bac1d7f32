"""Problem files in (``formats.records``) and results out: JSON or JSON Lines, written
atomically.

Every output goes through ``atomic_path`` (files) or ``write_stdout`` (stdout):

- a regular file (or a new one) is written to a temporary file in its folder and renamed
  over the target, so a failed or interrupted run never leaves a half-written file;
- an existing target that is not a regular file (a device such as ``/dev/null``, a FIFO)
  is written in place, never replaced;
- a target that cannot be written, or a write that fails (a full disk or device, a closed
  pipe), is an ``InputError`` naming the file, with no temporary file left behind.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import stat
import sys
import tempfile
from pathlib import Path

from ..core.errors import InputError

OUTPUT_OPTION = "-o/--output"


def is_special(path) -> bool:
    """True for an existing target that is neither a regular file nor a folder (a device,
    a FIFO, a socket): written in place, never replaced."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not stat.S_ISREG(mode) and not stat.S_ISDIR(mode)


def _reason(err: OSError) -> str:
    return err.strerror or str(err) or type(err).__name__


def cannot_write(path, err: OSError, option=OUTPUT_OPTION) -> InputError:
    return InputError(option, f"cannot write {path}: {_reason(err)}")


def check_output(path, option=OUTPUT_OPTION) -> Path:
    """An output file path that can be written: not a folder; its folder is created when
    missing and must take a new file (tried, not guessed: root passes permission checks
    that ``/proc`` or a read-only mount still refuse); refused with the reason otherwise.
    A device or FIFO must be writable (it is written in place)."""
    path = Path(path)
    if path.is_dir():
        raise InputError(option, f"{path} is a folder; give a file name")
    if is_special(path):
        if not os.access(path, os.W_OK):
            raise InputError(option, f"cannot write {path}: permission denied")
        return path
    folder = path.parent
    if folder.exists() and not folder.is_dir():
        raise InputError(option, f"cannot write {path}: {folder} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(option, f"cannot create the folder {folder}: {_reason(err)}") from None
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=folder)
    except OSError as err:
        raise InputError(option, f"cannot write {path}: {folder} takes no new file "
                         f"({_reason(err)})") from None
    os.close(fd)
    os.unlink(probe)
    if path.exists() and not os.access(path, os.W_OK):
        raise InputError(option, f"cannot overwrite {path}: permission denied")
    return path


def check_output_folder(path, force=False, option="-o") -> Path:
    """An output folder, created when missing; refused with the reason when it is a file,
    cannot be created or written, or already holds files (unless ``force``)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(option, f"{path} is a file; give a folder")
    if path.is_dir() and not force:
        with os.scandir(path) as entries:
            if next(entries, None) is not None:
                raise InputError(option, f"{path} is not empty: give a new folder, or "
                                 "--force to write into it")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(option, f"cannot create the folder {path}: "
                         f"{err.strerror or err}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise InputError(option, f"cannot write into {path}: permission denied")
    return path


@contextlib.contextmanager
def atomic_path(path, option=OUTPUT_OPTION):
    """A temporary path (same suffix) whose content becomes ``path``'s on success: renamed
    over a regular file, copied into a device or FIFO.  Any ``OSError`` on the way (in the
    block too: a full disk) is an ``InputError`` naming ``path``; the temporary file is
    removed whatever happens."""
    path = Path(path)
    special = is_special(path)
    try:  # beside a regular target (same file system, for the rename); a device's folder
        # (/dev) need not take files, so its copy waits in the system's temporary folder
        fd, temporary = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix,
                                         dir=None if special else path.parent)
    except OSError as err:
        raise cannot_write(path, err, option) from None
    os.close(fd)
    try:
        yield temporary
        if special:
            _copy_into(temporary, path)
        else:
            os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes it private
            os.replace(temporary, path)
    except OSError as err:
        raise cannot_write(path, err, option) from None
    finally:
        with contextlib.suppress(OSError):
            os.unlink(temporary)


def _copy_into(source, target):
    """``source``'s bytes written into the existing ``target`` (opened without O_CREAT or
    O_TRUNC: a device or FIFO stays what it is; a FIFO waits for its reader)."""
    fd = os.open(target, os.O_WRONLY | getattr(os, "O_NOCTTY", 0))
    with open(source, "rb") as src, os.fdopen(fd, "wb") as dst:
        shutil.copyfileobj(src, dst)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomically(path, text: str, option=OUTPUT_OPTION):
    with atomic_path(path, option) as temporary:
        Path(temporary).write_text(text)


def write_stdout(text: str):
    """``text`` on stdout, flushed; a failed write (``> /dev/full``, a closed pipe) is an
    ``InputError`` naming stdout."""
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
    except OSError as err:
        raise _stdout_failed(err) from None


def flush_stdout():
    """Flush stdout (what ``print`` left in its buffer), as ``write_stdout``."""
    try:
        sys.stdout.flush()
    except OSError as err:
        raise _stdout_failed(err) from None
    except ValueError:  # closed
        pass


class _CheckedStream:
    """A text stream whose failed writes and flushes are the ``InputError`` naming stdout."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text):
        try:
            return self._stream.write(text)
        except OSError as err:
            raise _stdout_failed(err) from None

    def writelines(self, lines):
        for line in lines:
            self.write(line)

    def flush(self):
        try:
            return self._stream.flush()
        except OSError as err:
            raise _stdout_failed(err) from None

    def __getattr__(self, name):
        return getattr(self._stream, name)


@contextlib.contextmanager
def checked_stdout():
    """Within this block every write to stdout (``print`` in a demo script too) that fails
    raises the ``InputError`` naming stdout, not an ``OSError`` from wherever it was."""
    stream = sys.stdout
    if stream is None or isinstance(stream, _CheckedStream):
        yield
        return
    sys.stdout = _CheckedStream(stream)
    try:
        yield
    finally:
        sys.stdout = stream


def _stdout_failed(err: OSError) -> InputError:
    """The error naming stdout; stdout then goes to the null device, so that the
    interpreter's last flush of what is left in its buffer does not fail again."""
    name = "stdout"
    with contextlib.suppress(OSError, ValueError, AttributeError):
        fd = sys.stdout.fileno()
        with contextlib.suppress(OSError):  # the file it goes to, where the system says
            target = os.readlink(f"/proc/self/fd/{fd}")
            if target.startswith("/"):
                name = f"stdout ({target})"
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, fd)
        os.close(devnull)
    return InputError(name, f"cannot write: {_reason(err)}")


def records_text(records, is_lines) -> str:
    if is_lines:
        return "".join(json.dumps(r) + "\n" for r in records)
    return json.dumps(records[0], indent=1) + "\n"


def write_json_records(records, is_lines, out=None):
    """Results as JSON (one record) or JSON Lines, to ``out`` (atomically) or stdout."""
    text = records_text(records, is_lines)
    if out is None:
        write_stdout(text)
    else:
        write_text_atomically(out, text)
