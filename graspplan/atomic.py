"""Write outputs so that nothing half-written is ever left looking complete.

Single files: :func:`atomic_path` / :func:`write_text_atomic` write under a temporary name beside
the file and rename it into place.

A command's outputs (the convention every ``graspplan`` command follows; a new command reuses
these three helpers):

- :func:`output_dir` for ``--out DIR``: the path is checked before any work (not ``''``, not a
  file, a name the file system accepts, a writable place, not holding an input file, nothing in it
  but this command's own earlier outputs), a lock refuses a second command writing to the same
  DIR, the command writes into a fresh temporary directory beside DIR, and when it succeeds that
  directory takes DIR's place in one rename: DIR then holds exactly this command's outputs. When
  it fails (an error, a signal) the temporary directory is removed and so are this command's
  earlier outputs in DIR, so none of them can be mistaken for the result of this command.
- :func:`output_file` for ``--out FILE`` (and files rewritten in place): the same checks and lock,
  a temporary file beside FILE renamed over it on success, removed on failure.
- :func:`check_cache_dir` for ``--cache-dir``: a directory that exists or can be made, writable.
- :func:`check_output_file`: the checks of :func:`output_file` alone, before the work of a command
  whose library function writes its file itself (atomically, with :func:`write_text_atomic`).

Every OSError of these checks becomes an :class:`~graspplan.errors.InputError` naming the path
and the flag. Landing is done with SIGINT and SIGTERM held back (:mod:`graspplan.signals`), after
checking that none arrived.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import hashlib
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path

from graspplan import signals
from graspplan.errors import InputError
from graspplan.schema import describe_os_error

_TMP_PREFIX = ".graspplan-tmp-"
_LOCK_PREFIX = ".graspplan-lock-"


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it to ``path`` only if the block succeeds.

    The temporary file is removed when the block raises, so a failed run leaves no output file.
    """
    final = Path(path)
    final.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{final.name[:200]}.", suffix=".tmp", dir=final.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        # mkstemp makes the file owner-only; give it the permissions a plain open() would have.
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, final)
    finally:
        tmp.unlink(missing_ok=True)


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


# -- checks ---------------------------------------------------------------------------------------

def _os_error(exc: OSError, path: Path, field: str, doing: str) -> InputError:
    return InputError(f"cannot {doing}: {describe_os_error(exc)}", source=path, field=field)


def _name_key(path: Path) -> str:
    """A short fixed-length key of a path's name, for the temporary and lock files beside it (a
    name near the file system's limit would not fit a prefix)."""
    return hashlib.sha256(os.fsencode(path.name)).hexdigest()[:16]


def _check_target(path: str | os.PathLike, field: str, kind: str) -> Path:
    """The absolute path of an output (``kind`` "directory" or "file"): not '', a name the file
    system takes, inside a directory that exists or can be made and is writable."""
    text = os.fspath(path)
    if text == "":
        raise InputError(f"expected a {kind} name, got ''", field=field)
    target = Path(os.path.abspath(text))
    if target.name in ("", ".", ".."):
        target = target.resolve()
    try:
        parent = target.parent.resolve()
        target = parent / target.name
        for ancestor in (parent, *parent.parents):  # the nearest existing ancestor must be a directory
            if ancestor.exists():
                if not ancestor.is_dir():
                    raise InputError(f"{ancestor} is a file, not a directory", source=target, field=field)
                break
        limit = os.pathconf(ancestor, "PC_NAME_MAX")
        for part in (*parent.relative_to(ancestor).parts, target.name):
            if len(os.fsencode(part)) > limit:
                raise InputError(f"the name {part[:40]}... is {len(os.fsencode(part))} bytes, longer than the "
                                 f"file system allows ({limit})", source=target, field=field)
        if target.exists() and (target.is_dir() != (kind == "directory")):
            what = "a directory" if target.is_dir() else "a file"
            raise InputError(f"is {what}; expected a {kind}", source=target, field=field)
    except OSError as exc:
        raise _os_error(exc, target, field, f"write the {kind}") from None
    try:
        parent.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=_TMP_PREFIX, dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise _os_error(exc, target, field, f"write in {parent}") from None
    return target


def _check_not_inputs(target: Path, inputs: Iterable[str | os.PathLike], field: str, inside: bool) -> None:
    """InputError when an input file is ``target`` (or, ``inside``, lies within it)."""
    for given in inputs:
        path = Path(os.path.abspath(os.fspath(given)))
        with contextlib.suppress(OSError):
            path = path.resolve()
        if path == target or (inside and target in path.parents):
            where = "is" if path == target else "is inside"
            raise InputError(f"the input file {given} {where} the output {target}; writing it would destroy its "
                             "own input", source=target, field=field)


def check_output_file(path: str | os.PathLike, *, inputs: Iterable[str | os.PathLike] = (),
                      field: str = "--out") -> Path:
    """The absolute path of output file ``path`` after the checks of :func:`output_file` (for a
    command whose library function writes the file itself, atomically: check before the work)."""
    target = _check_target(path, field, "file")
    _check_not_inputs(target, inputs, field, inside=False)
    return target


def check_cache_dir(path: str | os.PathLike, field: str = "--cache-dir") -> Path:
    """``path`` as a directory a cache can be written to (made if missing); InputError otherwise."""
    target = _check_target(path, field, "directory")
    try:
        target.mkdir(exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=_TMP_PREFIX, dir=target)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise _os_error(exc, target, field, "write the cache directory") from None
    return target


# -- locks ----------------------------------------------------------------------------------------

@contextlib.contextmanager
def output_lock(target: Path, field: str) -> Iterator[None]:
    """Hold the lock of output ``target`` (a file beside it); InputError if another command holds it.

    The lock is an flock on ``.graspplan-lock-<key>`` beside the target, removed when released; a
    lock left by a killed process is free again (the kernel releases flocks of dead processes)."""
    lock_path = target.parent / f"{_LOCK_PREFIX}{_name_key(target)}"
    while True:
        try:
            fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise _os_error(exc, target, field, "create the lock file beside the output") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip()
            os.close(fd)
            who = f" (pid {holder})" if holder.isdigit() else ""
            raise InputError(f"another graspplan command{who} is writing to it; wait for it to finish", source=target,
                             field=field) from None
        try:  # the file may have been released and removed between our open and our lock: retry
            same = os.path.samestat(os.fstat(fd), os.stat(lock_path))
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield
    finally:
        with contextlib.suppress(OSError):
            os.unlink(lock_path)
        os.close(fd)


# -- output directories ---------------------------------------------------------------------------

def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths in one step (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    renameat2 = getattr(ctypes.CDLL(None, use_errno=True), "renameat2", None)  # the C library's (glibc >= 2.28)
    if renameat2 is None:
        return False
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):
        return False
    raise OSError(code, os.strerror(code), str(b))


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()


def _land_dir(tmp: Path, target: Path) -> None:
    """Make ``tmp`` the directory ``target`` in one rename (the old one, if any, is then removed)."""
    if not target.exists():
        os.rename(tmp, target)
    elif _exchange(tmp, target):
        _remove(tmp)  # it now holds the old outputs
    else:
        old = Path(tempfile.mkdtemp(prefix=_TMP_PREFIX, dir=target.parent))
        os.rename(target, old / "old")
        os.rename(tmp, target)
        _remove(old)


def _foreign(target: Path, own: Sequence[str]) -> list[str]:
    try:
        return sorted(entry.name for entry in os.scandir(target) if entry.name not in own)
    except OSError as exc:
        raise _os_error(exc, target, "--out", "read the output directory") from None


@contextlib.contextmanager
def output_dir(path: str | os.PathLike, *, own: Sequence[str], command: str,
               inputs: Iterable[str | os.PathLike] = (), replace: bool = True,
               field: str = "--out") -> Iterator[Path]:
    """The directory to write a command's outputs into; they land at ``path`` together when the
    block succeeds, and none is left when it fails (see the module docstring).

    Args:
        path: the ``--out`` directory (made if missing).
        own: the names of the files and folders this command writes; DIR may hold nothing else.
        command: the command's name, for messages (e.g. "graspplan bench").
        inputs: input files of the command, which must not be in DIR.
        replace: whether this command's earlier outputs in DIR may be replaced (bench asks for
            ``--force``); if not, a non-empty DIR is refused.
        field: the flag named in errors.

    Yields:
        a fresh empty directory beside ``path`` (same file system) to write the outputs into.

    Raises:
        InputError: the path is unusable, holds other files or an input, or is locked.
    """
    target = _check_target(path, field, "directory")
    _check_not_inputs(target, inputs, field, inside=True)
    if target.exists():
        foreign = _foreign(target, own)
        if foreign:
            shown = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
            raise InputError(f"holds files {command} does not write ({shown}); give an empty or new directory",
                             source=target, field=field)
        if not replace and any(target.iterdir()):
            raise InputError(f"holds the outputs of an earlier {command}; --force replaces them", source=target,
                             field=field)
    with contextlib.ExitStack() as stack:
        with signals.deferred():  # the lock, the temporary directory and their clean-up come together
            stack.enter_context(output_lock(target, field))
            for stale in target.parent.glob(f"{_TMP_PREFIX}{_name_key(target)}-*"):
                _remove(stale)  # left by a killed command (the lock is ours)
            state = {"tmp": None, "landed": False}
            stack.callback(_clean_up, state, target, own)
            try:
                state["tmp"] = Path(tempfile.mkdtemp(prefix=f"{_TMP_PREFIX}{_name_key(target)}-", dir=target.parent))
                os.chmod(state["tmp"], 0o777 & ~_umask())
            except OSError as exc:
                raise _os_error(exc, target, field, "write the output directory") from None
        yield state["tmp"]
        with signals.deferred():  # a signal now is acted on once the outputs have landed
            signals.check()
            _land_dir(state["tmp"], target)
            state["landed"] = True


def _clean_up(state: dict, target: Path, own: Sequence[str]) -> None:
    """After a command that did not land its outputs: remove its temporary directory and its
    earlier outputs in ``target``."""
    if state["landed"] or state["tmp"] is None:  # landed, or refused before starting
        return
    with signals.deferred():
        _remove(state["tmp"])
        if target.is_dir():
            for name in own:
                _remove(target / name)


@contextlib.contextmanager
def output_file(path: str | os.PathLike, *, inputs: Iterable[str | os.PathLike] = (),
                field: str = "--out") -> Iterator[Path]:
    """A temporary file to write one output into; it replaces ``path`` when the block succeeds and
    is removed when it fails (``path`` is then untouched). Checks and lock as :func:`output_dir`;
    ``inputs`` must not be ``path`` (for a file rewritten in place, leave it out)."""
    target = check_output_file(path, inputs=inputs, field=field)
    with contextlib.ExitStack() as stack:
        with signals.deferred():  # the lock, the temporary file and its clean-up come together
            stack.enter_context(output_lock(target, field))
            try:
                fd, name = tempfile.mkstemp(prefix=f"{_TMP_PREFIX}{_name_key(target)}-", dir=target.parent)
                os.close(fd)
            except OSError as exc:
                raise _os_error(exc, target, field, "write the file") from None
            tmp = Path(name)
            stack.callback(tmp.unlink, missing_ok=True)  # gone already once landed
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        with signals.deferred():
            signals.check()
            os.replace(tmp, target)
