"""The renderer: derivation Description -> files of every backend, with provenance.

Each template receives one context (the backend's data object) plus a ``header`` naming
the template, the geometry, its hash and the kinegen version. An inputs hash over the
geometry, the derivation's and kinegen's sources and the templates decides whether a
folder is stale.
"""

import hashlib
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

import jinja2

from . import __version__, escape, paths
from . import progress as _progress
from .backends import BACKENDS

MANIFEST = "MANIFEST.json"
_INFO = "\0derivation"  # key of the copied manifest's derivation facts (never a path)


def _hashed_sources():
    """(label, file) of every source a generated folder depends on. Labels are the
    files' paths in the repository, so the hash is the same installed or editable."""
    here = Path(__file__).parent
    roots = [
        ("templates", paths.TEMPLATES),
        ("derivation", paths.DERIVATION),
        ("src/kinegen/backends", here / "backends"),
        ("src/kinegen/plain", here / "plain"),
    ]
    for label, root in roots:
        for f in sorted(root.rglob("*")):
            if (
                f.is_file()
                and f.suffix in {".py", ".j2", ".c", ".h"}
                and "__pycache__" not in f.parts
            ):
                yield f"{label}/{f.relative_to(root).as_posix()}", f
    for name in ("render.py", "escape.py", "status.py", "geometry.py"):
        yield f"src/kinegen/{name}", here / name


def inputs_hash(geometry):
    """sha256 over everything a generated folder depends on (not the rest of kinegen)."""
    h = hashlib.sha256(geometry.sha256.encode())
    h.update(__version__.encode())
    for label, f in _hashed_sources():
        h.update(label.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def environment(backend):
    paths.require_repo()
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(paths.TEMPLATES / backend),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters.update(escape.FILTERS)  # text from outside enters only through these
    return env


def render_backend(desc, backend, geometry_label, inputs_sha256=None):
    """{relative output path: text} of one backend; the banners name the inputs hash
    (``inputs_hash`` of the geometry, which ``generate`` passes)."""
    module = BACKENDS[backend]
    ctx = module.context(desc)
    env = environment(backend)
    out = {}
    for template, pattern in module.TEMPLATES.items():
        header = {
            "template": f"templates/{backend}/{template}",
            "geometry": desc.name,
            "geometry_source": geometry_label,
            "geometry_sha256": desc.geometry_sha256,
            "inputs_sha256": inputs_sha256 or "not recorded",
            "version": __version__,
        }
        text = env.get_template(template).render(**ctx, header=header)
        out[f"{backend}/{pattern.format(name=desc.name)}"] = text
    return out


class OutputError(Exception):
    """``generate`` refuses to write: the folder holds another geometry's output, is a
    symlink, or is not a kinegen output folder. The message names the folder and why."""


def generator_versions():
    """The versions of the libraries whose output the generated files depend on
    (SymPy: cse order and printers; CasADi: .casadi serialisation; Jinja2: rendering)."""
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for package in ("sympy", "casadi", "jinja2"):
        try:
            out[package] = version(package)
        except PackageNotFoundError:  # pragma: no cover - a dependency of kinegen
            out[package] = "not installed"
    return out


def _sha256(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def read_manifest(folder):
    """The folder's MANIFEST.json as a dict, or None (missing); OutputError if unreadable."""
    path = Path(folder) / MANIFEST
    if path.is_symlink() or not path.exists():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise OutputError(f"{path}: not a readable kinegen manifest ({err})") from None
    if not isinstance(data, dict):
        raise OutputError(f"{path}: not a kinegen manifest (a JSON object was expected)")
    return data


def verify(folder, manifest=None):
    """Problems of ``folder`` against its manifest's per-file sha256 (empty: intact):
    a missing, edited, symlinked or unlisted file."""
    return [f"{rel}: {problem}" for rel, problem in _bad_files(Path(folder), manifest).items()]


def _bad_files(folder, manifest=None):
    """{relative path (or the manifest's): problem} of every file that does not match."""
    manifest = read_manifest(folder) if manifest is None else manifest
    if manifest is None:
        return {MANIFEST: "missing"}
    hashes = manifest.get("sha256")
    if not isinstance(hashes, dict):
        return {MANIFEST: "has no per-file sha256 (written by an older kinegen)"}
    listed = manifest.get("files")
    if not isinstance(listed, list) or not all(isinstance(r, str) for r in listed):
        return {MANIFEST: "'files' is not a list of paths"}
    bad = {}
    for rel in listed:
        path = folder / rel
        if not _safe_rel(rel):
            bad[rel] = "not a path inside the folder"
        elif any(p.is_symlink() for p in [path, *path.parents][: len(Path(rel).parts)]):
            bad[rel] = "is a symlink"
        elif not path.is_file():
            bad[rel] = "missing"
        elif _sha256(path) != hashes.get(rel):
            bad[rel] = "edited (sha256 differs from the manifest)"
    return bad


def _safe_rel(rel):
    """A relative path of plain names (no '..', '.', absolute part or empty name)."""
    parts = rel.split("/")
    return (
        all(p not in {"", ".", ".."} and "\\" not in p for p in parts)
        and not Path(rel).is_absolute()
    )


def _same_geometry(old, geometry):
    """Is the old manifest's output the same geometry (same bytes, or the same file)?"""
    if old.get("geometry_sha256") == geometry.sha256:
        return True
    path = _geometry_path(geometry)
    return path is not None and old.get("geometry_path") == path


def _geometry_path(geometry):
    if geometry.source.startswith("<"):
        return None
    return os.path.abspath(geometry.source)


def _from_shipped(geometry, digest, backends, folder):
    """{rel: text} of ``backends`` copied from a current output of this geometry (same
    inputs hash and geometry bytes, every file intact): kinegen's own committed output
    (paths.GENERATED) or ./generated of the working directory; else {}."""
    for root in (paths.GENERATED, paths.default_out_root()):
        found = _current_files(root / geometry.name, geometry, digest, backends, folder)
        if found:
            return found
    return {}


def _current_files(source, geometry, digest, backends, folder):
    try:
        if not source.is_dir() or source.resolve() == folder.resolve():
            return {}
        old = read_manifest(source)
        if (
            old is None
            or old.get("inputs_sha256") != digest
            or old.get("geometry_sha256") != geometry.sha256
            or not all(b in old.get("backends", []) for b in backends)
            or _bad_files(source, old)
        ):
            return {}
        found = {
            rel: (source / rel).read_text(encoding="utf-8")
            for rel in old["files"]
            if rel.split("/")[0] in backends
        }
        found[_INFO] = old.get("derivation", {})
        return found
    except (OSError, OutputError, UnicodeDecodeError):
        return {}


def _write_tree(root, files):
    for rel, text in files.items():
        if not _safe_rel(rel):
            raise OutputError(f"refusing to write {rel!r}: not a path inside the folder")
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "x", encoding="utf-8", newline="") as f:  # "x": a fresh file only
            f.write(text)


def _swap_in(tmp, folder):
    """Rename ``tmp`` to ``folder``; an existing ``folder`` is renamed aside first and
    removed after (never followed: rmtree removes symlinks, not their targets)."""
    old = None
    if folder.exists() or folder.is_symlink():
        old = Path(tempfile.mkdtemp(prefix=f".{folder.name}.old-", dir=folder.parent))
        os.rename(folder, old / "x")
    os.rename(tmp, folder)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def generate(
    geometry,
    out_root=None,
    backends=None,
    force=False,
    describe=None,
    progress=None,
):
    """Render ``backends`` (default: all) for ``geometry`` into ``out_root/<name>/``.

    ``out_root`` defaults to ./generated in the working directory. The folder is
    written whole into a temporary folder beside it and renamed into place (never
    left partial); a folder holding another geometry's output (or that is not a
    kinegen folder, or is a symlink) is refused with OutputError unless ``force``.
    Skipped when the inputs hash is unchanged and every file matches the manifest's
    sha256. Backends not asked for are kept from the old folder when it is current.
    ``progress(text)`` is called before each step that can take seconds.

    Returns a report dict: folder, files, whether skipped, why regenerated, timings.
    """
    from kinegen.derivation.description import describe as _describe

    out_root = Path(out_root) if out_root else paths.default_out_root()
    folder = out_root / geometry.name
    digest = inputs_hash(geometry)
    backends = list(BACKENDS) if backends is None else list(backends)
    unknown = [b for b in backends if b not in BACKENDS]
    if unknown:
        raise ValueError(f"unknown backend {unknown[0]!r}: choose from {', '.join(BACKENDS)}")
    if folder.is_symlink():
        raise OutputError(
            f"{folder}: is a symlink; kinegen does not write through it (remove it or "
            "choose another --out)"
        )
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{folder}: exists and is not a folder")
    old = read_manifest(folder) if folder.is_dir() else None
    reason = "new folder"
    if folder.is_dir():
        if old is None:
            if any(folder.iterdir()) and not force:
                raise OutputError(
                    f"{folder}: exists without {MANIFEST} (not a kinegen output folder); "
                    "refusing to replace it (use --force or another --out)"
                )
            reason = "no manifest"
        elif not _same_geometry(old, geometry) and not force:
            raise OutputError(
                f"{folder}: holds the output of another geometry named {geometry.name!r} "
                f"(from {old.get('geometry_source', '?')}, sha256 "
                f"{str(old.get('geometry_sha256'))[:12]}...; this one is {geometry.source}, "
                f"{geometry.sha256[:12]}...); refusing to replace it (use --force or "
                "another --out)"
            )
        else:
            problems = verify(folder, old)
            current = old.get("inputs_sha256") == digest
            have = old.get("backends", [])
            if current and not problems and all(b in have for b in backends) and not force:
                return {"folder": str(folder), "skipped": True, "files": old["files"]}
            if force:
                reason = "--force"
            elif not current:
                reason = "inputs changed"
            elif problems:
                reason = "; ".join(problems[:3]) + (" ..." if len(problems) > 3 else "")
            else:
                reason = "backends added"
    say = progress or _progress.say
    t0 = time.perf_counter()
    label = Path(geometry.source).name if not geometry.source.startswith("<") else geometry.source
    files = _from_shipped(geometry, digest, backends, folder) if not force and not describe else {}
    if files:  # the installed package's committed output is current: copy, do not derive
        desc = None
        derivation_info = files.pop(_INFO)
        reason += " (copied from a current output of this geometry)"
    else:
        say(f"{geometry.name}: deriving (SymPy, several seconds)")
        desc = (describe or _describe)(geometry)
        derivation_info = desc.info
        for backend in backends:
            say(f"{geometry.name}: rendering the {backend} backend")
            files.update(render_backend(desc, backend, label, digest))
    t_derive = time.perf_counter() - t0
    # Other backends of the old folder stay if it is current and their files intact.
    keep, kept = [], {}
    if old is not None and old.get("inputs_sha256") == digest:
        bad = _bad_files(folder, old)
        if MANIFEST not in bad:
            for b in old.get("backends", []):
                mine = [r for r in old["files"] if r.split("/")[0] == b]
                if b in BACKENDS and b not in backends and not any(r in bad for r in mine):
                    keep.append(b)
                    kept.update({r: (folder / r).read_text(encoding="utf-8") for r in mine})
    files.update(kept)
    all_backends = [b for b in BACKENDS if b in backends or b in keep]
    info = {
        "geometry": geometry.name,
        "geometry_source": label,
        "geometry_sha256": geometry.sha256,
        "inputs_sha256": digest,
        "kinegen_version": __version__,
        "generator_versions": generator_versions(),
        "backends": all_backends,
        "files": sorted(files),
        "sha256": {
            rel: hashlib.sha256(files[rel].encode("utf-8")).hexdigest() for rel in sorted(files)
        },
        "derivation": derivation_info,
    }
    path = _geometry_path(geometry)
    if path is not None:
        info["geometry_path"] = path
    out_root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{geometry.name}.tmp-", dir=out_root))
    try:
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o777 & ~mask)  # mkdtemp makes it 0700; a folder as mkdir makes it
        _write_tree(tmp, files)
        (tmp / MANIFEST).write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")
        _swap_in(tmp, folder)
        if progress is None:
            _progress.done()
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return {
        "folder": str(folder),
        "skipped": False,
        "reason": reason,
        "files": sorted(files),
        "derive_seconds": t_derive,
        "total_seconds": time.perf_counter() - t0,
        "description": desc,
        "info": derivation_info,
    }
