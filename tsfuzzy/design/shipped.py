"""The design files shipped with tsfuzzy, found by name (``tsfuzzy design lugre_saturated``).

The repository keeps them at its top level, ``designs/*.toml``; the wheel
carries the same files as the package data of ``tsfuzzy.designs`` (the
``package-dir`` entry in ``pyproject.toml`` maps that package to the
repository's ``designs/`` folder, so the files exist once). An installed
wheel therefore has them in ``tsfuzzy/designs/``; a source checkout (an
editable install, or the clone on ``sys.path``) has them in ``designs/`` next
to the package.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from ..exceptions import DesignFileError

__all__ = ["shipped_folder", "shipped_designs", "resolve_design", "first_sentence", "design_summary"]

_PACKAGE = Path(__file__).resolve().parents[1]  # the tsfuzzy package folder

#: A sentence ends at ., ! or ? followed by white space and a capital letter (not "0.5", not "et al. 2001").
_SENTENCE_END = re.compile(r"(?<=[.!?])\s+(?=[A-Z])")


def shipped_folder() -> Path | None:
    """The folder holding the shipped design files.

    Returns
    -------
    Path or None
        ``tsfuzzy/designs`` of an installed wheel, else the ``designs``
        folder of the source checkout the package was imported from (it
        holds the project's ``pyproject.toml``), else None.
    """
    installed = _PACKAGE / "designs"
    if installed.is_dir():
        return installed
    checkout = _PACKAGE.parent
    if (checkout / "designs").is_dir() and (checkout / "pyproject.toml").is_file():
        return checkout / "designs"
    return None


def shipped_designs() -> dict[str, Path]:
    """The shipped design files by name (the file name without ``.toml``), sorted by name.

    Returns
    -------
    dict of str to Path
        Empty when no shipped folder is found.

    Examples
    --------
    >>> from tsfuzzy.design.shipped import shipped_designs
    >>> "pendulum_pdc" in shipped_designs()
    True
    """
    folder = shipped_folder()
    if folder is None:
        return {}
    return {p.stem: p for p in sorted(folder.glob("*.toml"))}


def resolve_design(arg: str | Path) -> Path:
    """The design file that ``tsfuzzy design ARG`` runs: a file, else a shipped design of that name.

    Parameters
    ----------
    arg : str or Path
        A path to a design file, or the name of a shipped design (with or
        without ``.toml``).

    Returns
    -------
    Path
        ``arg`` itself when it exists (a file, or a directory, which
        :func:`~tsfuzzy.design.spec.load_design` refuses by name), else the
        shipped file.

    Raises
    ------
    DesignFileError
        When ``arg`` is neither an existing path nor a shipped name; the
        message lists the shipped names.
    """
    path = Path(arg)
    if path.exists():
        return path
    names = shipped_designs()
    name = path.name[:-len(".toml")] if path.name.endswith(".toml") else path.name
    if path.parent == Path(".") and name in names:
        return names[name]
    listed = ", ".join(names) if names else "none found (no designs folder next to the package)"
    raise DesignFileError(f"{arg}: no such design file, and not the name of a shipped design "
                          f"(shipped: {listed}; `tsfuzzy designs` describes them)")


def first_sentence(text: str) -> str:
    """The first sentence of ``text``, its white space collapsed.

    Parameters
    ----------
    text : str

    Returns
    -------
    str

    Examples
    --------
    >>> first_sentence("A servo at 0.045 m/s, Tanaka et al. 2001. The gain is relay-like.")
    'A servo at 0.045 m/s, Tanaka et al. 2001.'
    """
    return _SENTENCE_END.split(" ".join(text.split()), maxsplit=1)[0]


def design_summary(path: str | Path) -> str:
    """The first sentence of a design file's ``description`` (empty when it has none).

    Parameters
    ----------
    path : str or Path
        A design file.

    Returns
    -------
    str

    Raises
    ------
    DesignFileError
        When the file cannot be read or is not TOML.
    """
    try:
        raw = tomllib.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise DesignFileError(f"{path}: cannot read its description: {' '.join(str(exc).split())}") from None
    description = raw.get("description", "")
    return first_sentence(description) if isinstance(description, str) else ""
