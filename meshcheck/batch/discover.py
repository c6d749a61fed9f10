"""Which files a run looks at: folders walked for mesh files, sorted, with include/exclude.

Patterns are gitignore-style (pathspec), matched against paths relative to the folder walked.
Symlinks are not followed unless asked, and then loops are cut by remembering each folder's
(device, inode). Only regular files are yielded from a walk; FIFOs, devices and sockets found
there are skipped with a warning (a named one is a usage error, decided by the CLI).
"""

from __future__ import annotations

import os
import stat
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass

from meshcheck.io import MESH_EXTENSIONS

#: mesh formats meshcheck does not read (yet): found in a folder, they are counted and named
#: in a warning instead of passing without a word
OTHER_MESH_EXTENSIONS = (
    ".amf", ".fbx", ".dae", ".3ds", ".step", ".stp", ".iges",
    ".igs", ".wrl", ".x3d", ".usd", ".usda", ".usdc", ".usdz", ".blend",
)  # fmt: skip


@dataclass(frozen=True)
class Selection:
    """Which files of a walk count. Globs match paths relative to their root (a config's
    folder) or, without one, to the folder walked; `force_exclude` applies `exclude` to files
    named directly too (relative to the working folder without a root)."""

    include: tuple[str, ...] = ()
    exclude: tuple[str, ...] = ()
    follow_symlinks: bool = False
    include_root: str | None = None
    exclude_root: str | None = None
    force_exclude: bool = False


def _spec(patterns: tuple[str, ...]):
    if not patterns:
        return None
    import pathspec

    return pathspec.GitIgnoreSpec.from_lines(patterns)


def discover(
    paths: Iterable[str],
    selection: Selection = Selection(),
    warn: Callable[[str], None] = lambda message: None,
    unreadable: Callable[[str, str], None] | None = None,
    other_meshes: Callable[[str], None] | None = None,
) -> Iterator[str]:
    """Expand folders into their mesh files (sorted per folder argument); files pass as given.

    Files of mesh formats meshcheck does not read are passed to `other_meshes`.

    A folder that cannot be listed (permissions, a path too long) is reported to `unreadable`
    as (folder, reason): the user asked for what is in it, so it becomes an error record,
    never a silent skip (without the callback it is a warning)."""
    include, exclude = _spec(selection.include), _spec(selection.exclude)

    def relative(full: str, root: str | None, walked: str) -> str:
        base = os.path.abspath(root) if root else os.path.abspath(walked)
        return os.path.relpath(os.path.abspath(full), base).replace(os.sep, "/")

    for path in paths:
        if not os.path.isdir(path):
            named_rel = relative(path, selection.exclude_root, os.getcwd())
            if selection.force_exclude and exclude is not None and exclude.match_file(named_rel):
                continue
            yield path
            continue
        found = []
        for full in _walk(path, selection.follow_symlinks, warn, unreadable, other_meshes):
            if exclude is not None and exclude.match_file(
                relative(full, selection.exclude_root, path)
            ):
                continue
            if include is not None and not include.match_file(
                relative(full, selection.include_root, path)
            ):
                continue
            found.append(full)
        yield from sorted(found)


def _walk(
    top: str,
    follow: bool,
    warn: Callable[[str], None],
    unreadable: Callable[[str, str], None] | None = None,
    other_meshes: Callable[[str], None] | None = None,
) -> Iterator[str]:
    def cannot(folder: str, what: str, error: OSError) -> None:
        reason = f"cannot {what} folder ({error.strerror or error})"
        if unreadable is None:
            warn(f"{folder}: {reason}")
        else:
            unreadable(folder, reason)

    seen: set[tuple[int, int]] = set()
    stack = [top]
    while stack:
        folder = stack.pop()
        try:
            info = os.stat(folder)
        except OSError as error:
            cannot(folder, "read", error)
            continue
        key = (info.st_dev, info.st_ino)
        if key in seen:
            warn(f"{folder}: symlink loop, not followed again")
            continue
        seen.add(key)
        try:
            entries = sorted(os.scandir(folder), key=lambda e: e.name)
        except OSError as error:
            cannot(folder, "list", error)
            continue
        for entry in entries:
            try:
                if entry.is_symlink() and not follow:
                    continue
                if entry.is_dir(follow_symlinks=follow):
                    stack.append(entry.path)
                    continue
                if not entry.name.lower().endswith(MESH_EXTENSIONS):
                    if other_meshes and entry.name.lower().endswith(OTHER_MESH_EXTENSIONS):
                        other_meshes(entry.path)
                    continue
                mode = entry.stat(follow_symlinks=follow).st_mode
            except OSError:
                continue  # vanished or dangling link
            if stat.S_ISREG(mode):
                yield entry.path
            else:
                warn(f"{entry.path}: not a regular file, skipped")
