"""Escaping filters: text from outside (a geometry file's name) into generated code.

Nothing a user controls reaches a generated file except through one of these. Each
percent-encodes (urllib's ``quote``, RFC 3986) every character outside a small set that
is inert in that language's comments, so a file named ``robot\\nimport os; ...`` can
neither end a comment nor start a statement, and the original name is recoverable
(``urllib.parse.unquote``). Identifiers (the geometry ``name``) are validated by the
loader instead; numbers are printed by SymPy's printers.
"""

from urllib.parse import quote

# Inert inside a comment of every target language: no newline or other line break,
# no '*' or '/' (C's "*/"), no '\\' (C line splice, make's comment continuation),
# no '?' (C trigraphs such as "??/"), no '#', '$', quotes or backticks.
_COMMENT_SAFE = " ()+,.:;<=>@[]{}"

# What must never appear in the escaped text, per language (checked after escaping,
# so a change of the safe set above cannot silently open a hole).
_FORBIDDEN = {
    "c": ("*/", "/*", "\\", "??", "\n", "\r"),
    "python": ("\n", "\r", "\f", "\v", "\x1c", "\x1d", "\x1e", "\x85", "\u2028", "\u2029"),
    "make": ("\\", "\n", "\r", "$"),
}


def comment_text(text, language, max_length=120):
    """``text`` escaped for a one-line comment in ``language`` (c, python, make)."""
    escaped = quote(str(text), safe=_COMMENT_SAFE)
    if len(escaped) > max_length:
        escaped = escaped[: max_length - 3] + "..."
    for bad in _FORBIDDEN[language]:
        if bad in escaped:  # unreachable with the safe set above: a guard, not a path
            raise ValueError(f"escaping for {language} comments left {bad!r} in {escaped!r}")
    return escaped


def c_comment(text):
    return comment_text(text, "c")


def py_comment(text):
    return comment_text(text, "python")


def make_comment(text):
    return comment_text(text, "make")


FILTERS = {"c_comment": c_comment, "py_comment": py_comment, "make_comment": make_comment}
