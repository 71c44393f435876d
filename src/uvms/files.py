"""Reading a user's files and writing results safely: one reader of text and YAML files, output
checks before any work, atomic files and folders, strict JSON.

* :func:`read_text` / :func:`read_yaml` read every file a user names (a scenario, a sweep or
  identification specification, a replay configuration, a model file): a folder, a missing
  file, a binary file, text that is not UTF-8 (a Latin-1 comment) or YAML that does not parse
  is a one-line error naming the argument, the file and the place (byte offset or line).
* :func:`check_not_an_input` / :func:`check_inputs_outside` refuse an output file that is one of
  the command's inputs, and an output folder that is an input or holds one where the command
  writes (symbolic links resolved), ``--overwrite`` or not: an output never replaces an input.

* :func:`check_output_file` / :func:`check_output_dir` run before a command simulates
  anything: an output path that is a file where a folder is wanted (or the reverse), a missing
  parent folder, or a place without write permission is a :class:`uvms.ConfigError` naming
  the argument.
* :func:`atomic_write` writes to a temporary name in the same folder and moves it into place
  with ``os.replace``: a reader never sees half a file, a killed process leaves the old one.
* :class:`RunFolder` locks an output folder (:class:`FolderLock`, an OS lock), builds a run in
  a hidden folder inside it and moves the files into place when complete, with a manifest
  (``run.json``: package version, configuration, sha256 of every file). Only files a manifest
  records are ever replaced or removed: a user's own files in the folder are never touched.
* :func:`dumps` is strict JSON: NaN and Inf become ``null`` (``allow_nan=False`` proves it),
  NumPy scalars and arrays become numbers and lists.
"""

from __future__ import annotations

import errno as _errno
import hashlib
import importlib.util
import json
import math
import os
import shutil
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any

from uvms.errors import ConfigError

MANIFEST = "run.json"


# ---------------------------------------------------------------------- JSON
def seconds(x) -> str:
    """A time for people: ``55.3 s``, ``0.125 s``, not ``55.300000000000004 s`` (to the ms)."""
    if x is None or x != x:
        return "n/a"
    return f"{float(x):.3f}".rstrip("0").rstrip(".") + " s"


def jsonable(x: Any) -> Any:
    """``x`` with NaN/Inf as None, tuples as lists, NumPy values as Python values, paths as str."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, Path):
        return str(x)
    if hasattr(x, "tolist") and type(x).__module__ == "numpy":  # ndarray and NumPy scalars
        return jsonable(x.tolist())
    if hasattr(x, "model_dump"):  # pydantic models
        return jsonable(x.model_dump(mode="json"))
    return x


def dumps(obj: Any, indent: int | None = 2, **kw) -> str:
    """Strict JSON text of ``obj`` (see :func:`jsonable`); raises ``ValueError`` on anything left
    that strict JSON cannot hold."""
    return json.dumps(jsonable(obj), indent=indent, allow_nan=False, **kw)


def sha256(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


# ---------------------------------------------------------------------- reading a user's files
def read_text(path: str | Path, arg: str = "", what: str = "a text file", error: type = ConfigError) -> str:
    """The text of a file a user named, as UTF-8, or one line (``error``, default
    :class:`uvms.ConfigError`) naming ``arg``, the file and what is wrong: it is a folder, it is
    missing or unreadable, it is binary (a NUL byte), or its bytes are not UTF-8 (the offset of
    the first bad byte, and its line). ``what`` says what was expected (``a YAML file``)."""
    if path is None or not str(path).strip():
        raise error(f"{arg or 'file'}: expected {what}, got an empty string")
    p = Path(path)
    label = f"{arg} {p}" if arg else str(p)
    try:
        data = p.read_bytes()
    except IsADirectoryError:
        raise error(f"{label}: is a folder, expected {what}") from None
    except FileNotFoundError:
        raise error(f"{label}: no such file (expected {what})") from None
    except OSError as exc:
        raise error(f"{label}: cannot read it: {exc.strerror or exc}") from None
    nul = data.find(b"\0")
    if nul >= 0:
        raise error(f"{label}: not a text file (a NUL byte at byte offset {nul}); expected {what}")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise error(
            f"{label}: not UTF-8 text (byte 0x{data[exc.start]:02x} at byte offset {exc.start}, line {line}); "
            f"expected {what} saved as UTF-8"
        ) from None


def yaml_error(exc: Exception) -> str:
    """One line for a YAML error: the problem and where (``found duplicate key 'a' at line 2, column 1``)."""
    mark = getattr(exc, "problem_mark", None)
    what = getattr(exc, "problem", None) or " ".join(str(exc).split())
    return what + (f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "")


def read_yaml(path: str | Path, arg: str = "", what: str = "a YAML file", loader=None, error: type = ConfigError):
    """The data of a YAML file a user named (:func:`read_text`, then ``loader``: default PyYAML's
    safe loader, libyaml's where installed), or one line naming ``arg``, the file and the place
    of the first problem. An empty file is ``None``: the caller says what it expected."""
    import yaml

    text = read_text(path, arg, what, error)
    label = f"{arg} {Path(path)}" if arg else str(Path(path))
    try:
        if loader is not None:
            return yaml.load(text, Loader=loader)
        try:  # libyaml's parser where PyYAML has it: ~5x faster; the same data
            return yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
        except yaml.YAMLError:  # the pure-Python parser's message (with the line and column)
            return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise error(f"{label}: not valid YAML: {yaml_error(exc)}") from None


def _same_file(a: Path, b: Path) -> bool:
    """Whether two paths name one file: the same place with symbolic links resolved (a dangling
    link is where it points), or one existing file by two names (a hard link)."""
    try:
        if a.resolve() == b.resolve():
            return True
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except (OSError, RuntimeError):  # a link loop
        return False


def _given(inputs):
    return [(arg, Path(p)) for arg, p in inputs if p is not None and str(p).strip()]


def check_not_an_input(out: str | Path, arg: str, inputs) -> None:
    """Refuse, before any work, an output file ``out`` (argument ``arg``) that is one of the
    command's inputs, ``inputs`` as ``(argument, path)`` pairs (None: not given), whatever
    ``--overwrite`` says: an output never replaces an input (:func:`_same_file`)."""
    if out is None or not str(out).strip():
        return
    for i_arg, i in _given(inputs):
        if _same_file(Path(out), i):
            raise ConfigError(
                f"{arg} {out}: is the input {i_arg} {i}; an output never replaces an input, "
                f"--overwrite or not; choose another {arg}"
            )


def check_inputs_outside(folder: str | Path, arg: str, inputs, writes=()) -> None:
    """Refuse, before any work, an output folder ``folder`` (argument ``arg``) that is one of the
    command's ``inputs`` (``(argument, path)`` pairs), or that holds one of them where the command
    replaces or removes files: a file the folder's ``run.json`` records (an earlier run's), or one
    of ``writes`` (names relative to the folder; a name ending in ``/`` is a whole subfolder).
    Symbolic links are resolved. A user's own file elsewhere in the folder is never touched, so
    it may be an input."""
    folder = Path(folder)
    try:
        root = folder.resolve()
    except (OSError, RuntimeError):
        return
    recorded = recorded_files(read_manifest(folder)) if folder.is_dir() else set()
    for i_arg, i in _given(inputs):
        try:
            rel = i.resolve().relative_to(root).as_posix()
        except (OSError, RuntimeError, ValueError):
            continue  # not inside the folder
        if rel == ".":
            raise ConfigError(
                f"{arg} {folder}: is the input {i_arg} {i}; an output never replaces an input; choose another {arg}"
            )
        if rel in recorded or any(rel == w or (w.endswith("/") and rel.startswith(w)) for w in writes):
            raise ConfigError(
                f"{arg} {folder}: the input {i_arg} {i} is a file this command writes into the "
                f"folder (an output never replaces an input, --overwrite or not); copy it out of the "
                f"folder or choose another {arg}"
            )


# ---------------------------------------------------------------------- atomic files
def _tmp_name(path: Path) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")


#: errors of writing a file that are the place's, not the program's: refused in one line
_USER_ERRNOS = {
    _errno.EACCES,
    _errno.EPERM,
    _errno.EROFS,
    _errno.ENOENT,
    _errno.ENOTDIR,
    _errno.EISDIR,
    _errno.ENOSPC,
    _errno.EDQUOT,
    _errno.ENAMETOOLONG,
    _errno.EINVAL,
    _errno.EEXIST,
}


def atomic_write(path: str | Path, write: Callable[[Path], Any]) -> Path:
    """Call ``write(tmp)`` for a temporary file beside ``path``, then ``os.replace`` it onto ``path``."""
    path = Path(path)
    tmp = _tmp_name(path)
    try:
        write(tmp)
        os.replace(tmp, path)
    except PermissionError as exc:  # a place the user may not write (``-o /sys/x.urdf``): one line
        raise ConfigError(f"{path}: cannot write it: {exc.strerror or exc}") from None
    except OSError as exc:
        if exc.errno not in _USER_ERRNOS:
            raise
        raise ConfigError(f"{path}: cannot write it: {exc.strerror or exc}") from None
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    return atomic_write(path, lambda p: p.write_text(text))


def cache_dir() -> Path | None:
    """The per-user cache folder (uvms.control.cache, uvms.model.cache): ``$UVMS_CACHE_DIR`` if
    set, else ``$XDG_CACHE_HOME/uvms`` (default ``~/.cache/uvms``); None when ``UVMS_NO_CACHE`` is
    set (to anything but "" or "0")."""
    if os.environ.get("UVMS_NO_CACHE", "") not in ("", "0"):
        return None
    d = os.environ.get("UVMS_CACHE_DIR")
    if d:
        return Path(d)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "uvms"


def hash_versions(h, dists) -> None:
    """Feed the hash ``h`` the installed version of each distribution in ``dists`` ("-" for one
    not installed): what a cached result depends on of the libraries that made it."""
    from importlib.metadata import PackageNotFoundError, version

    for dist in dists:
        try:
            h.update(f"{dist} {version(dist)};".encode())
        except PackageNotFoundError:
            h.update(f"{dist} -;".encode())


def hash_sources(h, parts) -> None:
    """Feed the hash ``h`` the name and bytes of every uvms source in ``parts`` (package-relative
    files, or folders: every ``.py`` below them): what a cached result depends on of the code."""
    import uvms

    root = Path(uvms.__file__).parent
    for rel in parts:
        p = root / rel
        for f in sorted(p.rglob("*.py")) if p.is_dir() else [p]:
            h.update(str(f.relative_to(root)).encode())
            h.update(f.read_bytes() if f.exists() else b"<missing>")


# ---------------------------------------------------------------------- cache entries
def file_digests(paths) -> list[tuple[str, str]] | None:
    """``(path, sha256)`` of each file, or None when one cannot be read."""
    out = []
    for f in dict.fromkeys(map(str, paths)):
        try:
            out.append((f, sha256(f)))
        except OSError:
            return None
    return out


def files_unchanged(digests) -> bool:
    """Whether every file of :func:`file_digests` still has the content it had."""
    try:
        return all(sha256(f) == digest for f, digest in digests)
    except OSError:
        return False


def read_entry(path: str | Path) -> bytes | None:
    """The payload of a cache entry of :func:`write_entry`, or None when it is missing or does not
    verify (its recorded sha256 is not the payload's: truncated, damaged)."""
    try:
        blob = Path(path).read_bytes()
    except OSError:
        return None
    payload = blob[65:]
    return payload if blob[:64] == hashlib.sha256(payload).hexdigest().encode() else None


def write_entry(path: str | Path, payload: bytes) -> None:
    """Keep ``payload`` at ``path`` behind its sha256 and a newline, atomically (its folders
    made); a place that cannot be written is not an error (the entry is not kept)."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        blob = hashlib.sha256(payload).hexdigest().encode() + b"\n" + payload
        atomic_write(path, lambda p: p.write_bytes(blob))
    except (OSError, ConfigError):
        pass


# ---------------------------------------------------------------------- checks
def _nonempty_arg(path, arg: str) -> Path:
    if path is None or not str(path).strip():
        raise ConfigError(f"{arg}: expected a path, got an empty string")
    return Path(path)


def _writable_parent(path: Path, arg: str, create: bool) -> Path:
    """The nearest existing ancestor of ``path`` must be a writable folder; with ``create`` the
    missing folders between are allowed (they are made later), without it the parent must exist."""
    parent = path.parent if str(path.parent) else Path(".")
    if not create and not parent.is_dir():
        what = "is not a folder" if parent.exists() else "does not exist"
        raise ConfigError(f"{arg} {path}: the folder {parent} {what}")
    anc = parent
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir():
        raise ConfigError(f"{arg} {path}: {anc} is a file, not a folder")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise ConfigError(f"{arg} {path}: cannot write in {anc} (permission denied or read-only)")
    return anc


def _refuse_dangling(path: Path, arg: str, what: str) -> None:
    """A symbolic link to nothing: neither followed (a folder made where the user did not say)
    nor replaced (the user's link lost)."""
    if path.is_symlink() and not path.exists():
        raise ConfigError(
            f"{arg} {path}: is a symbolic link to {os.readlink(path)}, which does not exist; "
            f"create the {what} it points to, remove the link, or choose another {arg}"
        )


def check_output_file(path: str | Path, arg: str, overwrite: bool = False) -> Path:
    """Check before any work that ``path`` can be written as a file: its folder exists and is
    writable, it is not a folder, and it does not exist unless ``overwrite``."""
    path = _nonempty_arg(path, arg)
    _refuse_dangling(path, arg, "file")
    if path.is_dir():
        raise ConfigError(f"{arg} {path}: is a folder, expected a file name")
    if path.exists() and not overwrite:
        raise ConfigError(f"{arg} {path}: the file exists; use --overwrite to replace it")
    _writable_parent(path, arg, create=False)
    return path


def check_output_dir(path: str | Path, arg: str) -> Path:
    """Check before any work that ``path`` can be (or is) a writable folder; missing parents are fine."""
    path = _nonempty_arg(path, arg)
    _refuse_dangling(path, arg, "folder")
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{arg} {path}: is a file, expected a folder")
    if path.is_dir():
        if not os.access(path, os.W_OK | os.X_OK):
            raise ConfigError(f"{arg} {path}: cannot write in this folder (permission denied or read-only)")
    _writable_parent(path, arg, create=True)
    return path


def _ours(name: str) -> bool:
    """uvms's own bookkeeping inside an output folder: the lock file and unfinished temporary folders."""
    return name == LOCK or name.startswith(".uvms.tmp.")


def is_empty_dir(path: Path) -> bool:
    """A folder holding nothing but uvms's lock file (or leftovers of a killed uvms process)."""
    return path.is_dir() and all(_ours(p.name) for p in path.iterdir())


# ---------------------------------------------------------------------- locks
#: the lock file inside an output folder (:func:`os_lock`: an OS lock, released when the process ends)
LOCK = ".uvms.lock"


class LockHeld(Exception):
    """The lock file is locked by another process (:func:`os_lock`)."""


class _FlockLock:
    """An exclusive lock on the file ``path`` through ``fcntl.flock``, taken at once or never
    (:class:`LockHeld`): the lock ``filelock`` takes on POSIX, so the two exclude each other,
    without importing ``filelock`` (~40 ms: it imports asyncio). The lock is the open file's,
    released when the process ends."""

    def __init__(self, path: Path):
        self.path = path
        self._fd: int | None = None
        self._other: _FileLock | None = None  # where this file system has no flock

    def acquire(self) -> None:
        import fcntl

        for _ in range(10):  # the file unlinked between our open and our lock (a releasing process): again
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                os.close(fd)
                if exc.errno in (_errno.EACCES, _errno.EAGAIN, _errno.EWOULDBLOCK):
                    raise LockHeld(str(self.path)) from None
                if exc.errno in (_errno.ENOSYS, _errno.EOPNOTSUPP):  # (a network file system)
                    self._other = _FileLock(self.path)
                    self._other.acquire()
                    return
                raise
            try:
                same = os.path.samestat(os.fstat(fd), os.stat(self.path))
            except OSError:
                same = False
            if same:
                self._fd = fd
                return
            os.close(fd)
        raise LockHeld(str(self.path))

    def release(self) -> None:
        if self._other is not None:
            self._other.release()
        fd, self._fd = self._fd, None
        if fd is not None:
            os.close(fd)  # (closing the only descriptor releases its flock)


class _FileLock:
    """``filelock``'s lock on ``path`` (Windows, or a POSIX system without ``fcntl.flock``)."""

    def __init__(self, path: Path):
        from filelock import FileLock

        self._lock = FileLock(path, timeout=0)

    def acquire(self) -> None:
        from filelock import Timeout

        try:
            self._lock.acquire()
        except Timeout:
            raise LockHeld(str(self._lock.lock_file)) from None

    def release(self) -> None:
        self._lock.release()


def os_lock(path: Path) -> _FlockLock | _FileLock:
    """An exclusive, non-blocking lock on the file ``path`` (made if missing): ``acquire()``
    raises :class:`LockHeld` when another process holds it, ``release()`` frees it. The operating
    system's lock, so a killed process holds it no longer: ``fcntl.flock`` where it exists, else
    ``filelock`` (Windows)."""
    try:
        import fcntl

        fcntl.flock  # noqa: B018 -- present on every POSIX system but a few exotic ones
    except (ImportError, AttributeError):
        return _FileLock(path)
    return _FlockLock(path)


class FolderLock:
    """An exclusive lock on the output folder ``folder`` (made if missing), taken at once or never:
    a folder another uvms process is writing into is a :class:`uvms.ConfigError` naming ``arg``.
    The lock is the operating system's (:func:`os_lock`), so a killed process holds it no longer.
    :meth:`release` removes the folder again when this process made it and left nothing in it (and
    the parent folders it made for it, when they hold nothing else).
    Within one process the lock is re-entrant: a command may take it before its cheap checks and
    the library function it calls (``run_sweep``) take it again."""

    _held: dict = {}  # resolved folder -> [the FolderLock holding it, how many hold it]

    def __new__(cls, folder: str | Path, arg: str = "--out"):
        entry = cls._held.get(Path(folder).resolve())
        if entry is not None:
            entry[1] += 1
            return entry[0]
        return super().__new__(cls)

    def __init__(self, folder: str | Path, arg: str = "--out"):
        if Path(folder).resolve() in self._held:  # taken again by this process: __new__ counted it
            return
        self.folder = Path(folder)
        self.made = not self.folder.exists()
        self._made_top = self.folder.absolute()  # the outermost folder the mkdir below makes
        while self.made and not self._made_top.parent.exists():
            self._made_top = self._made_top.parent
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"{arg} {self.folder}: cannot write there: {exc.strerror or exc}") from None
        self._lock = os_lock(self.folder / LOCK)
        try:
            self._lock.acquire()
        except LockHeld:
            raise ConfigError(
                f"{arg} {self.folder}: another uvms process is writing into this folder; wait for "
                f"it to finish or choose another folder"
            ) from None
        except OSError as exc:
            raise ConfigError(f"{arg} {self.folder}: cannot lock it: {exc.strerror or exc}") from None
        self._key = self.folder.resolve()
        self._held[self._key] = [self, 1]

    def release(self) -> None:
        entry = self._held.get(getattr(self, "_key", None))
        if entry is None or entry[0] is not self:
            return
        entry[1] -= 1
        if entry[1] > 0:
            return
        del self._held[self._key]
        if self.made and is_empty_dir(self.folder):  # a new folder the command left empty: as it was
            for p in self.folder.iterdir():
                if p.is_dir():
                    shutil.rmtree(p, ignore_errors=True)
            (self.folder / LOCK).unlink(missing_ok=True)
            self._lock.release()
            folder = self.folder.absolute()
            while True:  # and the parents it made for it (none of them holds anything else then)
                try:
                    folder.rmdir()
                except OSError:
                    return
                if folder == self._made_top:
                    return
                folder = folder.parent
        self._lock.release()


# ---------------------------------------------------------------------- run folders
def read_manifest(folder: str | Path) -> dict | None:
    try:
        m = json.loads((Path(folder) / MANIFEST).read_text())
    except (OSError, ValueError):
        return None
    return m if isinstance(m, dict) else None


def verify_manifest(folder: str | Path, version: str | None = None) -> tuple[bool, str]:
    """Whether every file listed in ``folder/run.json`` exists with its recorded sha256 (and the
    manifest was written by package ``version`` when given); ``(ok, reason)``."""
    folder = Path(folder)
    m = read_manifest(folder)
    if m is None:
        return False, f"no readable {MANIFEST}"
    if version is not None and m.get("uvms_version") != version:
        return False, f"made by uvms {m.get('uvms_version')}, this is {version}"
    files = m.get("files")
    if not isinstance(files, dict) or not files:
        return False, f"{MANIFEST} lists no files"
    for name, digest in files.items():
        p = folder / name
        if not p.is_file():
            return False, f"{name} is missing"
        if sha256(p) != digest:
            return False, f"{name} does not match its recorded sha256"
    return True, "ok"


def write_manifest(folder: Path, files: list[Path], root: Path | None = None, **meta) -> Path:
    """``folder/run.json`` with ``meta``, the package version and the sha256 of ``files`` (paths
    under ``root``, default ``folder``; recorded relative to it)."""
    import uvms

    root = folder if root is None else root
    doc = {
        "uvms_version": uvms.__version__,
        **meta,
        "files": {Path(f).relative_to(root).as_posix(): sha256(f) for f in files},
    }
    return atomic_write_text(folder / MANIFEST, dumps(doc) + "\n")


def record_in_manifest(folder: str | Path, path: str | Path) -> bool:
    """Add (or update) ``path``, a file inside ``folder``, in ``folder/run.json`` with its sha256,
    so that a file a later command writes into a run folder (``uvms animate``'s default
    ``animation.html``) keeps the manifest true: :func:`verify_manifest` still passes, and a rerun
    of the run replaces or removes it like its own files. Returns False (and changes nothing) when
    ``folder`` holds no readable manifest."""
    folder = Path(folder)
    m = read_manifest(folder)
    if m is None or not isinstance(m.get("files"), dict):
        return False
    m["files"][Path(path).resolve().relative_to(folder.resolve()).as_posix()] = sha256(path)
    atomic_write_text(folder / MANIFEST, dumps(m) + "\n")
    return True


def recorded_files(manifest: dict | None) -> set[str]:
    """The file names (relative, ``/``-separated) a manifest lists, ``run.json`` itself included."""
    files = (manifest or {}).get("files")
    return ({str(k) for k in files} | {MANIFEST}) if isinstance(files, dict) else set()


class RunFolder:
    """The output folder of one command: checked and locked before any work, written when complete.

    ``RunFolder(out, identity, arg="--out", overwrite=False)`` checks ``out`` at once and takes
    its lock (:class:`FolderLock`; a second process is refused):

    * missing or empty: fine;
    * a uvms output folder (``run.json``) of the same ``identity``: fine, a rerun
      (:attr:`rerun` is True);
    * one of another identity: refused unless ``overwrite`` (:attr:`replaced`);
    * a folder that is not empty and holds no ``run.json``: always refused, but for one that
      holds only the command's ``keep`` cache (its first run, interrupted): that run resumes.

    Only the files a run recorded in its ``run.json`` are ever replaced or removed; whatever
    else the folder holds (a user's ``notes.txt``, an ``analysis/`` folder) is never touched. The
    command writes into :attr:`tmp` (a hidden folder inside ``out``); :meth:`commit` moves each
    file into place with ``os.replace``, removes the files of the earlier run that this one did
    not write, and writes the new manifest last. :meth:`discard` (an error, Ctrl-C) leaves the
    folder as it was. Both release the lock.

    With ``in_place`` there is no :attr:`tmp`: the command writes into ``out`` itself (it holds a
    cache, such as ``uvms reproduce``'s sweep store, the subfolder ``keep``), and
    :meth:`commit` records every file it finds there except ``keep`` and the files that were
    there before and are not the earlier run's. ``outputs`` names what the command writes: one
    of them in the folder but not recorded by the earlier run is refused before any work.
    ``legacy`` names a file that marks a folder written by uvms before run.json existed (a
    rerun that records nothing old). ``inputs`` (``(argument, path)`` pairs: the files the
    command reads) are refused where the command would replace them (:func:`check_inputs_outside`).
    """

    def __init__(
        self,
        out: str | Path,
        identity: dict,
        arg: str = "--out",
        overwrite: bool = False,
        *,
        in_place: bool = False,
        outputs: tuple[str, ...] = (),
        keep: str | None = None,
        legacy: str | None = None,
        inputs=(),
    ):
        self.out = check_output_dir(out, arg)
        check_inputs_outside(self.out, arg, inputs, (*outputs, *([f"{keep}/"] if keep else [])))
        self.arg = arg
        self.identity = jsonable(identity)
        self.rerun = False
        self.replaced = False
        self.keep = keep
        self._refuse_foreign(legacy)  # before the lock: not even a lock file in a folder that is not ours
        self.lock = FolderLock(self.out, arg)
        try:
            self.old = self._check(overwrite, outputs, legacy)
            self._foreign = set(_files_under(self.out, keep)) - recorded_files(self.old) if in_place else set()
            for p in self.out.iterdir():  # left by a killed uvms process (we hold the lock)
                if p.name.startswith(".uvms.tmp."):
                    shutil.rmtree(p, ignore_errors=True)
            self.tmp = self.out
            if not in_place:
                self.tmp = self.out / f".uvms.tmp.{os.getpid()}.{uuid.uuid4().hex[:8]}"
                try:
                    self.tmp.mkdir()
                except OSError as exc:
                    raise ConfigError(f"{arg} {self.out}: cannot write there: {exc.strerror or exc}") from None
        except BaseException:
            self.lock.release()
            raise

    def _only_kept(self) -> bool:
        """Whether the folder holds only the command's kept cache (``keep``, a sweep store or
        empty) and uvms's own lock and staging: the first run of this command, interrupted before
        it wrote its manifest. The same command resumes there."""
        if self.keep is None or not self.out.is_dir():
            return False
        names = [p for p in self.out.iterdir() if p.name != LOCK and not p.name.startswith(".uvms.tmp.")]
        store = self.out / self.keep
        return (
            [p.name for p in names] == [self.keep]
            and store.is_dir()
            and ((store / "sweep.json").is_file() or is_empty_dir(store))
        )

    def _refuse_foreign(self, legacy) -> None:
        """A folder that is not empty and that no uvms command wrote (no run.json) is refused."""
        if not self.out.is_dir() or is_empty_dir(self.out) or (self.out / MANIFEST).is_file() or self._only_kept():
            return
        if legacy is not None and (self.out / legacy).is_file():
            return
        if (self.out / "sweep.json").is_file():
            raise ConfigError(
                f"{self.arg} {self.out}: holds a sweep (sweep.json; its runs are in runs/<key>); "
                f"choose a new or empty folder"
            )
        raise ConfigError(
            f"{self.arg} {self.out}: the folder is not empty and is not a uvms output folder "
            f"(no {MANIFEST}); choose a new or empty folder"
        )

    def _check(self, overwrite: bool, outputs, legacy) -> dict | None:
        if is_empty_dir(self.out) or self._only_kept():
            return None
        self._refuse_foreign(legacy)  # again, under the lock
        old = read_manifest(self.out)
        if old is None and (self.out / MANIFEST).is_file():
            raise ConfigError(
                f"{self.arg} {self.out}: its {MANIFEST} is not readable JSON; move the folder away "
                f"or choose another folder"
            )
        if old is None:  # a folder of uvms before run.json (legacy)
            self.rerun = True
            return None
        arg = self.arg
        if old.get("identity") == self.identity:
            self.rerun = True
        elif not overwrite:
            raise ConfigError(
                f"{arg} {self.out}: holds the output of another configuration or another command; use "
                f"--overwrite to replace it, or choose another folder"
            )
        else:
            self.replaced = True
        self._refuse_unrecorded(recorded_files(old), outputs)
        return old

    def _refuse_unrecorded(self, recorded: set[str], names) -> None:
        folders = {p.as_posix() for n in recorded for p in Path(n).parents}  # figures/ of figures/x.png
        clash = sorted(n for n in names if n not in recorded and n not in folders and (self.out / n).exists())
        if clash:
            raise ConfigError(
                f"{self.arg} {self.out}: {clash[0]} is not a file of the earlier run (its "
                f"{MANIFEST} does not list it); move it away or choose another folder"
            )

    def commit(self, files: list[Path] | None = None) -> list[Path]:
        """Move ``files`` (paths inside :attr:`tmp`) into place, remove the earlier run's files
        this run did not write, write the manifest; returns the final paths, ``run.json`` last.
        In place, ``files`` is None: every file the command left in the folder."""
        try:
            if files is None:
                names = sorted(set(_files_under(self.out, self.keep)) - self._foreign - {MANIFEST})
            else:
                names = [Path(f).relative_to(self.tmp).as_posix() for f in files]
            recorded = recorded_files(self.old)
            if self.tmp != self.out:
                self._refuse_unrecorded(recorded, names)
            if self.tmp != self.out:
                for name in names:
                    dest = self.out / name
                    dest.parent.mkdir(parents=True, exist_ok=True)
                    os.replace(self.tmp / name, dest)
            for name in sorted(recorded - set(names) - {MANIFEST}):  # the earlier run's, not rewritten
                stale = self.out / name
                if stale.is_file() or stale.is_symlink():
                    stale.unlink()
                _remove_empty_parents(stale.parent, self.out)
            final = [self.out / n for n in names]
            final.append(write_manifest(self.out, final, identity=self.identity))
            return final
        finally:
            self.discard()

    def discard(self) -> None:
        """Remove :attr:`tmp` (nothing of the folder's changes) and release the lock."""
        if self.tmp != self.out:
            shutil.rmtree(self.tmp, ignore_errors=True)
        self.lock.release()


def _files_under(root: Path, keep: str | None = None) -> list[str]:
    """The files under ``root`` (relative, ``/``-separated), without uvms's own bookkeeping and
    the subfolder ``keep``."""
    out = []
    for dirpath, dirnames, filenames in os.walk(root):
        rel = Path(dirpath).relative_to(root)
        if rel == Path("."):
            dirnames[:] = [d for d in dirnames if not _ours(d) and d != keep]
        out += [(rel / f).as_posix() for f in filenames if not (rel == Path(".") and _ours(f))]
    return out


def _remove_empty_parents(folder: Path, root: Path) -> None:
    while folder != root and root in folder.parents:
        try:
            folder.rmdir()  # only when empty
        except OSError:
            return
        folder = folder.parent


# ---------------------------------------------------------------------- tables
def write_csv(table, path: str | Path) -> Path:
    """A table as CSV: floats with the shortest repr that reads back exactly, NaN as an empty
    field, the header quoted, no index column. ``table`` is a DataFrame or a mapping of column
    name to 1-D array (e.g. :meth:`uvms.TimeSeries.columns`): the same bytes either way. With pyarrow
    installed its writer writes them (about 10x pandas' ``to_csv``); a mapping needs neither
    pandas nor pyarrow: without pyarrow :func:`csv_text` writes the same bytes."""
    path = Path(path)
    if isinstance(table, dict) and importlib.util.find_spec("pyarrow") is None:
        path.write_text(csv_text(table), newline="")
        return path
    from uvms.extras import require

    with require("studies", "write_csv of a DataFrame"):
        import pyarrow as pa
        import pyarrow.csv as pacsv

    if isinstance(table, dict):
        tab = pa.Table.from_arrays([_arrow_column(pa, k, v) for k, v in table.items()], names=[str(k) for k in table])
    else:
        tab = pa.Table.from_pandas(table, preserve_index=False)
    pacsv.write_csv(tab, path)
    return path


def csv_text(columns: dict) -> str:
    """The CSV :func:`write_csv` writes of a mapping of column name to 1-D array of numbers or
    booleans (pyarrow's layout, without pyarrow): the header's names quoted; a float as the
    shortest digits that read back exactly, in fixed notation for a decimal exponent from -6 to 9
    (``100``, ``0.000001``) and otherwise ``1e-7``, ``1.5e+10``; NaN an empty field; booleans
    ``true``/``false``."""
    import numpy as np

    cols = []
    for name, values in columns.items():
        a = np.asarray(values)
        if a.ndim != 1:
            raise ValueError(f"table: column {name!r} is not 1-D (shape {a.shape})")
        if a.dtype.kind == "b":
            cols.append(["true" if x else "false" for x in a.tolist()])
        elif a.dtype.kind in "iu":
            cols.append([str(x) for x in a.tolist()])
        elif a.dtype.kind == "f":
            a = a.astype(float, copy=False)
            # repr's fixed notation is pyarrow's for 1e-4 <= |x| < 1e9 but for a whole number's ".0"
            strs = [s[:-2] if s.endswith(".0") else s for s in map(repr, a.tolist())]
            m = np.abs(a)
            for i in np.flatnonzero(~(((m >= 1e-4) & (m < 1e9)) | (m == 0.0))).tolist():
                strs[i] = _csv_float(float(a[i]))
            cols.append(strs)
        else:
            raise ValueError(f"table: column {name!r} holds {a.dtype}, not numbers (install pyarrow to write it)")
    header = ",".join('"' + str(k).replace('"', '""') + '"' for k in columns)
    return "\n".join([header, *map(",".join, zip(*cols))]) + "\n"


def _csv_float(x: float) -> str:
    """``x`` as pyarrow's CSV writer writes a double (:func:`csv_text`): Python's repr gives the
    shortest digits that read back; only their layout differs."""
    s = repr(x)
    if s.find(".", 0, 11) > 0 and "e" not in s:  # fixed notation, decimal exponent -4 to 9
        return s[:-2] if s.endswith(".0") else s
    if x != x:
        return ""
    if "inf" in s:
        return s
    sign = "-" if s[0] == "-" else ""
    s = s.lstrip("-")
    mant, _, ex = s.partition("e")
    ip, _, fp = mant.partition(".")
    if ex:  # d.ddde+XX
        digits, e = (ip + fp).rstrip("0") or "0", int(ex)
    elif ip != "0":  # ddd.ddd
        digits, e = (ip + fp).lstrip("0").rstrip("0") or "0", len(ip) - 1
    else:  # 0.000ddd
        stripped = fp.lstrip("0")
        digits, e = stripped.rstrip("0") or "0", -(len(fp) - len(stripped)) - 1
    if digits == "0":
        return sign + "0"
    if -7 < e < 10:
        if e >= 0:
            whole, frac = digits[: e + 1].ljust(e + 1, "0"), digits[e + 1 :]
            return sign + whole + ("." + frac if frac else "")
        return sign + "0." + "0" * (-e - 1) + digits
    return sign + digits[0] + ("." + digits[1:] if len(digits) > 1 else "") + ("e+" if e >= 0 else "e-") + str(abs(e))


def _arrow_column(pa, name, values):
    """A 1-D array as a pyarrow array, as ``Table.from_pandas`` makes it (NaN is null). Numbers
    and booleans are wrapped as buffers: ``pa.array`` of a NumPy array imports pandas (~0.25 s)."""
    import numpy as np

    a = np.ascontiguousarray(values)
    if a.ndim != 1:
        raise ValueError(f"table: column {name!r} is not 1-D (shape {a.shape})")
    if a.dtype.kind == "b":
        return pa.Array.from_buffers(pa.bool_(), len(a), [None, pa.py_buffer(np.packbits(a, bitorder="little"))])
    if a.dtype.isnative and (a.dtype.kind in "iu" or a.dtype in (np.float32, np.float64)):
        valid, nulls = None, 0
        if a.dtype.kind == "f":
            nan = np.isnan(a)
            nulls = int(nan.sum())
            if nulls:
                valid = pa.py_buffer(np.packbits(~nan, bitorder="little"))
        return pa.Array.from_buffers(pa.from_numpy_dtype(a.dtype), len(a), [valid, pa.py_buffer(a)], null_count=nulls)
    return pa.array(a, from_pandas=True)  # anything else: pyarrow's own conversion
